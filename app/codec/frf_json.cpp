#include "app/codec/frf_json.hpp"

#include <cmath>

#include "numerics/campaign/rig_validation.hpp"
#include "rt/core/error.hpp"
#include "app/codec/model_json.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

void require_4x4(const Mat& m, const std::string& at) {
  if (m.rows() != 4 || m.cols() != 4) throw ConfigError(at, "a 4 x 4 matrix (A x, A y, B x, B y)");
}

/// A resumed row, checked for what the result is assembled from.
void check_row(const json& row, const std::string& at, const campaign::FrfCampaignConfig& c) {
  if (!row.is_object()) throw ConfigError(at, "a committed FRF row (an object)");
  for (const char* k : {"index", "frequency_hz", "G_re", "G_im", "coherence", "std_error", "max_abs_y_um"})
    if (!row.contains(k)) throw ConfigError(at + "/" + k, "missing from the committed row");
  if (!row.at("index").is_number_integer()) throw ConfigError(at + "/index", "an integer point index");
  if (!row.at("frequency_hz").is_number() || !row.at("max_abs_y_um").is_number())
    throw ConfigError(at, "frequency_hz and max_abs_y_um are numbers");
  if (row.contains("ticks") && !row.at("ticks").is_number_integer()) throw ConfigError(at + "/ticks", "an integer");
  for (const char* k : {"G_re", "G_im", "coherence", "std_error"})
    require_4x4(matrix_from_json(row.at(k), at + "/" + k), at + "/" + k);
  const auto i = row.at("index").get<std::int64_t>();
  if (i < 0 || i >= static_cast<std::int64_t>(c.frequencies_hz.size()))
    throw ConfigError(at + "/index", "point " + std::to_string(i) + " is not one of this campaign's " +
                                         std::to_string(c.frequencies_hz.size()) + " frequencies");
  // Multisine points sit on the snapped bins; a stepped-sine point is at its
  // index's frequency, or it belongs to another campaign.
  const double f = row.at("frequency_hz").get<double>(), want = c.frequencies_hz[static_cast<size_t>(i)];
  if (c.method == campaign::FrfCampaignConfig::Method::kSteppedSine && std::abs(f - want) > 1e-12 * want)
    throw ConfigError(at + "/frequency_hz", "point " + std::to_string(i) + " of this campaign is at " +
                                                std::to_string(want) + " Hz, not " + std::to_string(f) + " Hz");
}

}  // namespace

json frf_json(const std::vector<CMat>& g) {
  json re = json::array(), im = json::array();
  for (const auto& m : g) {
    re.push_back(matrix_to_json(m.real()));
    im.push_back(matrix_to_json(m.imag()));
  }
  return {{"G_re", re}, {"G_im", im}};
}

ident::FrfData frf_from_json(const json& m, const std::string& prefix) {
  ident::FrfData d;
  if (!m.is_object() || !m.contains("frequencies_hz") || !m.contains("G_re") || !m.contains("G_im"))
    throw ConfigError(prefix, "a measured FRF needs frequencies_hz, G_re and G_im");
  try {
    d.frequencies_hz = m.at("frequencies_hz").get<std::vector<double>>();
    const size_t n = d.frequencies_hz.size();
    if (m.at("G_re").size() != n || m.at("G_im").size() != n)
      throw ConfigError(prefix + "/G_re", "one matrix per frequency");
    for (size_t k = 0; k < n; ++k) {
      const std::string at = "/" + std::to_string(k);
      const Mat re = matrix_from_json(m.at("G_re").at(k), prefix + "/G_re" + at);
      const Mat im = matrix_from_json(m.at("G_im").at(k), prefix + "/G_im" + at);
      require_4x4(re, prefix + "/G_re" + at);
      require_4x4(im, prefix + "/G_im" + at);
      CMat g(4, 4);
      g.real() = re;
      g.imag() = im;
      d.G.push_back(g);
      if (m.contains("coherence")) d.coherence.push_back(matrix_from_json(m.at("coherence").at(k), prefix + "/coherence" + at));
      if (m.contains("std_error")) d.std_error.push_back(matrix_from_json(m.at("std_error").at(k), prefix + "/std_error" + at));
    }
  } catch (const json::exception& e) {
    throw ConfigError(prefix, std::string("malformed measured FRF: ") + e.what());
  }
  return d;
}

json measured_frf_summary(const json& measured, std::size_t points) {
  json s = {{"points", points}, {"partial", false}};
  if (measured.contains("partial") && measured.at("partial").is_object()) {
    s["partial"] = true;
    for (const auto& [k, v] : measured.at("partial").items()) s[k] = v;
  }
  return s;
}

json frf_point_json(const campaign::FrfPoint& p) {
  return {{"index", p.index},
          {"frequency_hz", p.frequency_hz},
          {"G_re", matrix_to_json(p.G.real())},
          {"G_im", matrix_to_json(p.G.imag())},
          {"coherence", matrix_to_json(p.coherence)},
          {"std_error", matrix_to_json(p.std_error)},
          {"max_abs_y_um", p.max_abs_y_m * 1e6},
          {"ticks", p.ticks}};
}

std::map<int, json> resumed_frf_rows(const json& req, const campaign::FrfCampaignConfig& c) {
  std::map<int, json> rows;
  if (!req.contains("resume")) return rows;
  const json& points = req.at("resume").at("points");
  for (size_t k = 0; k < points.size(); ++k) {
    const std::string at = "/resume/points/" + std::to_string(k);
    check_row(points[k], at, c);
    const int i = points[k].at("index").get<int>();
    if (!rows.emplace(i, points[k]).second) throw ConfigError(at + "/index", "point " + std::to_string(i) + " is given twice");
  }
  return rows;
}

json frf_result_json(const std::vector<json>& rows, const campaign::FrfCampaignConfig& c, std::int64_t ticks,
                     double ts_s, int threads, const json& req, const io::SimBackendConfig& nominal) {
  json out;
  json f = json::array(), re = json::array(), im = json::array(), coh = json::array(), se = json::array(),
       maxy = json::array();
  std::vector<double> freqs;
  for (const auto& r : rows) {
    f.push_back(r.at("frequency_hz"));
    freqs.push_back(r.at("frequency_hz").get<double>());
    re.push_back(r.at("G_re"));
    im.push_back(r.at("G_im"));
    coh.push_back(r.at("coherence"));
    se.push_back(r.at("std_error"));
    maxy.push_back(r.at("max_abs_y_um"));
  }
  out["frequencies_hz"] = f;
  out["G_re"] = re;
  out["G_im"] = im;
  out["coherence"] = coh;
  out["std_error"] = se;
  out["max_abs_y_um"] = maxy;
  out["channels"] = {"A x", "A y", "B x", "B y"};
  out["method"] = c.method == campaign::FrfCampaignConfig::Method::kMultisine ? "multisine" : "stepped-sine";
  out["record"] = {{"record_samples", c.record_samples}, {"discard_samples", c.discard_samples},
                   {"pause_samples", c.pause_samples}, {"amplitude_A", c.amplitude_A}};
  out["ticks"] = ticks;
  out["rig_time_s"] = static_cast<double>(ticks) * ts_s;
  out["threads"] = threads;
  if (req.value("include_nominal_model", true)) out["model"] = {{"nominal", frf_json(campaign::rig_model_frf(nominal, freqs))}};
  return out;
}

}  // namespace amb::codec
