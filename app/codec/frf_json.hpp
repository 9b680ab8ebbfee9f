// The FRF campaign's JSON: its point rows (what a run commits, one per
// frequency), the result assembled from those rows, the rows a resumed
// campaign keeps, and a measured FRF read back for validation.
//
// Why the result is assembled from rows rather than from the campaign's
// structs: a resumed campaign keeps the rows an interrupted run committed,
// exactly as stored, next to the rows it measures now. Building every result
// from rows makes a resumed result equal, bit for bit, the one an
// uninterrupted run gives (a row's microns would not survive a trip through
// metres and back unchanged).
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "numerics/campaign/frf_campaign.hpp"
#include "rt/io/sim_backend.hpp"

namespace amb::codec {

/// {G_re, G_im}: one 4 x 4 matrix per frequency.
nlohmann::json frf_json(const std::vector<CMat>& g);
/// A measured FRF {frequencies_hz, G_re, G_im, coherence?, std_error?};
/// ConfigError under `prefix`.
ident::FrfData frf_from_json(const nlohmann::json& measured, const std::string& prefix);
/// What validation says of the FRF it fitted: {points, partial} and, for the
/// committed points of an unfinished frf run (measured.partial, from ambd),
/// that run's id, state and planned point count.
nlohmann::json measured_frf_summary(const nlohmann::json& measured, std::size_t points);

/// One committed row: index, frequency_hz, G_re, G_im, coherence, std_error
/// (4 x 4 each), max_abs_y_um, ticks.
nlohmann::json frf_point_json(const campaign::FrfPoint& p);

/// The rows of request "resume": {"points": [rows]} by point index. Each must
/// be a complete row of this campaign: an index of its frequency list (and,
/// stepped sine, that index's frequency), given once. ConfigError under
/// /resume/points/k.
std::map<int, nlohmann::json> resumed_frf_rows(const nlohmann::json& request, const campaign::FrfCampaignConfig& c);

/// The campaign's result from its rows (index order): the FRF arrays, the
/// record settings, ticks and rig time, and the nominal model's FRF unless
/// the request says include_nominal_model false.
nlohmann::json frf_result_json(const std::vector<nlohmann::json>& rows, const campaign::FrfCampaignConfig& c,
                               std::int64_t ticks, double ts_s, int threads, const nlohmann::json& request,
                               const io::SimBackendConfig& nominal);

}  // namespace amb::codec
