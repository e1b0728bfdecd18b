// Figures of a sweep, rendered with gnuplot from the results store only, each as PNG and SVG plus the
// gnuplot script that made them (data inline, so a user can restyle and rerun `gnuplot NAME.gp`):
// - bars:      per error column, the mean of every row with a std error bar (ours) beside the paper's value;
// - curves:    the training loss per epoch of every row (its first finished seed), per stage;
// - bev_rowK:  the BEV motion field of one test sample (the paper's Figures 8 and 9): ground truth and the
//              prediction after the evaluation protocol, arrows coloured by FG (red) / BG (blue).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace motionlab::report {

struct Table;

struct Figure {
  std::string name, title;       // name: file stem (bars, curves, bev_row0, ...)
  std::filesystem::path png;     // relative to the report folder
  std::string svg;               // the SVG document without its XML prolog, for inlining into HTML
  std::string png_base64;        // the PNG, inlined instead when the SVG is large (thousands of cells)
};

// SVGs above this size are inlined into the HTML as their PNG (a BEV field is ~0.7 MB of SVG, 0.1 MB of PNG).
constexpr std::size_t kInlineSvgLimit = 200 * 1024;

std::string base64(const std::string& bytes);

// The gnuplot executable found on PATH ($MOTIONLAB_GNUPLOT overrides), or empty.
std::string find_gnuplot();

// gnuplot scripts (datablocks inline) of the sweep's figures, keyed by file stem; the terminal lines
// are added by render_figures. Exposed for tests.
std::vector<std::pair<std::string, std::string>> figure_scripts(const std::filesystem::path& db, const Table& t);

// Renders the figures into <out>/figures/<sweep>/ (replacing that folder only once every figure is made).
// RuntimeFailure naming the script when gnuplot fails.
std::vector<Figure> render_figures(const std::filesystem::path& db, const Table& t, const std::filesystem::path& out,
                                   const std::string& gnuplot);

}  // namespace motionlab::report
