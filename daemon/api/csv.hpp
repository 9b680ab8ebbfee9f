// CSV of a run: the result's main table, flattened.
//
// Results are JSON of many shapes; a spreadsheet wants one table. The rule,
// in order: a run with committed point rows -> one CSV row per point; a
// result that is an array of objects -> its rows; an object holding arrays of
// objects -> the longest such array; an object holding equal-length arrays of
// numbers (column form, e.g. {speeds_rpm:[...], amp_um:[...]}) -> the longest
// group of them as columns; otherwise one row of the whole object. Nested
// objects flatten to dotted names ("planes.amb1.amp_um"), arrays to indexed
// names ("G_re.0.1"). Columns are the union of all rows' keys in first-seen
// order; missing cells are empty.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace amb::daemon {

std::string rows_to_csv(const std::vector<nlohmann::json>& rows);
std::string result_to_csv(const nlohmann::json& result);
/// RFC 4180 quoting when needed.
std::string csv_field(const std::string& s);

}  // namespace amb::daemon
