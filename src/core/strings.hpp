// Small string helpers shared by the config system and the CLI: edit distance, UTF-8 checks, joins.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace motionlab {

// Levenshtein distance (insert, delete, substitute all cost 1).
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate closest to `word`, if it is close enough to be a plausible typo.
std::optional<std::string> closest_match(std::string_view word, const std::vector<std::string>& candidates);

// Byte offset of the first invalid UTF-8 sequence, or nullopt when the text is valid UTF-8.
std::optional<std::size_t> find_invalid_utf8(std::string_view text);

std::string join(const std::vector<std::string>& parts, std::string_view sep);
std::vector<std::string> split(std::string_view text, char sep);
std::string trim(std::string_view text);

}  // namespace motionlab

namespace motionlab {

// The rule for every name that becomes a file name or a shell word (sweep names, dataset versions, ...):
// 1 to kMaxNameLength characters of [A-Za-z0-9._-], starting with a letter or a digit (so no hidden file,
// no `..`, no option-like leading '-'). Empty when `name` follows it, else what is wrong (for a message).
constexpr std::size_t kMaxNameLength = 100;
std::string name_problem(std::string_view name);
// `what: 'name' ...: <problem>` as an InputError when the name breaks the rule.
void check_name(std::string_view what, std::string_view name);

// The text with every byte outside printable ASCII written as \xNN (a name in a message: one line, valid
// UTF-8 whatever the name holds).
std::string ascii_escaped(std::string_view text);

// The text with control characters (newline, carriage return, NUL, ...) written as escapes (\n, \r, \x00),
// so that a message always stays one line.
std::string one_line(std::string_view text);

}  // namespace motionlab
