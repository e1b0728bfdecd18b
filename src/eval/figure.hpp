// The data behind the BEV motion-field figure (the paper's Figures 8 and 9): for one evaluation sample,
// every non-empty cell inside the ROI with its ground-truth 1 s displacement and GT FG/BG, and the
// prediction after the evaluation protocol (x2, predicted BG and |D| <= 0.2 m zeroed) with its predicted
// FG/BG. Displacements are stored in centimetres as integers to keep the file small.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "eval/metrics.hpp"

namespace motionlab::eval {

// How interesting a sample is for the figure: the number of ROI cells valid at +1 s whose GT displacement
// at 1 s is at least `moving_from` metres (ties: the earlier sample wins, so the choice is deterministic).
std::size_t moving_cells(const EvalSample& s, const EvalOptions& opt = {}, double moving_from = 0.5);

// {"sample", "H", "W", "cell_m", "border", "columns", "cells": [[i, j, gt_fg, pred_fg, gt_dx, gt_dy, dx, dy]
// ...]} with pred_fg = -1 when the model has no FG/BG head; gt_fg = -1 for cells without a hard category.
// (x_min, y_min): the grid's lower corner in metres, so cell (i, j) is centred at x_min + (i + 0.5) cell_m.
nlohmann::json bev_figure_data(const EvalSample& s, const std::string& sample, double cell_m, double x_min, double y_min,
                               const EvalOptions& opt = {});

}  // namespace motionlab::eval
