// The summary of a sweep, from its rows alone (so the local executor and the
// import of a cluster's result files summarise alike): zone probabilities,
// the worst case of each figure with its parameters, Spearman rank
// correlations parameter x figure, and the Pareto set of the chosen figures.
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "app/codec/sweep.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Lower is worse for margins; higher for everything else.
bool lower_is_worse(const std::string& figure) { return figure.rfind("min_", 0) == 0; }

double number_at(const json& obj, const std::string& key) {
  return obj.contains(key) && obj.at(key).is_number() ? obj.at(key).get<double>() : kNaN;
}

/// One row per sample index (the first seen), ordered by index.
std::vector<const json*> unique_rows(const std::vector<json>& rows) {
  std::map<std::size_t, const json*> by_index;
  for (const auto& r : rows) by_index.emplace(r.at("sample_index").get<std::size_t>(), &r);
  std::vector<const json*> out;
  for (const auto& [i, r] : by_index) out.push_back(r);
  return out;
}

std::vector<std::string> figure_names(const std::vector<const json*>& rows) {
  std::set<std::string> names;
  for (const json* r : rows)
    if (r->contains("figures"))
      for (const auto& [k, v] : r->at("figures").items()) names.insert(k);
  return {names.begin(), names.end()};
}

json zone_probabilities(const std::vector<const json*>& rows) {
  std::map<std::string, double> n = {{"A", 0}, {"B", 0}, {"C", 0}, {"D", 0}, {"unstable", 0}, {"error", 0}};
  for (const json* r : rows) {
    if (r->contains("error")) n["error"] += 1;
    else if (!r->at("stable").get<bool>()) n["unstable"] += 1;
    else n[r->at("zone").get<std::string>()] += 1;
  }
  json p = json::object();
  for (const auto& [k, v] : n) p[k] = rows.empty() ? 0.0 : v / static_cast<double>(rows.size());
  return p;
}

json worst_cases(const std::vector<const json*>& rows, const std::vector<std::string>& figures) {
  json w = json::object();
  for (const auto& f : figures) {
    const json* worst = nullptr;
    double wv = kNaN;
    for (const json* r : rows) {
      if (!r->contains("figures")) continue;
      const double v = number_at(r->at("figures"), f);
      if (!std::isfinite(v)) continue;
      if (!worst || (lower_is_worse(f) ? v < wv : v > wv)) {
        worst = r;
        wv = v;
      }
    }
    if (worst)
      w[f] = {{"value", wv}, {"sample_index", worst->at("sample_index")}, {"parameters", worst->at("parameters")}};
  }
  return w;
}

std::vector<double> column(const std::vector<const json*>& rows, const char* group, const std::string& key) {
  std::vector<double> c;
  for (const json* r : rows) c.push_back(r->contains(group) ? number_at(r->at(group), key) : kNaN);
  return c;
}

json rank_correlations(const SweepSpec& spec, const std::vector<const json*>& rows,
                       const std::vector<std::string>& figures) {
  json s = json::object();
  for (const auto& p : spec.parameters) {
    const auto x = column(rows, "parameters", p.name);
    json per = json::object();
    for (const auto& f : figures) {
      const double rho = sweep::spearman(x, column(rows, "figures", f));
      per[f] = std::isfinite(rho) ? json(rho) : json(nullptr);
    }
    s[p.name] = per;
  }
  return s;
}

json pareto_set(const SweepSpec& spec, const std::vector<const json*>& rows) {
  std::vector<std::vector<double>> obj;
  for (const auto& f : spec.pareto) obj.push_back(column(rows, "figures", f));
  json set = json::array();
  for (std::size_t k : sweep::pareto_front(obj)) {
    json figs = json::object();
    for (size_t j = 0; j < spec.pareto.size(); ++j) figs[spec.pareto[j]] = obj[j][k];
    set.push_back({{"sample_index", rows[k]->at("sample_index")}, {"parameters", rows[k]->at("parameters")},
                   {"figures", figs}});
  }
  return set;
}

}  // namespace

json summarize_sweep(const SweepSpec& spec, const std::vector<json>& rows) {
  const auto unique = unique_rows(rows);
  const auto figures = figure_names(unique);
  json s = {{"samples", spec.samples}, {"rows", unique.size()}, {"complete", unique.size() == spec.samples},
            {"zone_probability", zone_probabilities(unique)}, {"worst", worst_cases(unique, figures)},
            {"spearman", rank_correlations(spec, unique, figures)}};
  // O(n^2) dominance test: a design grid's few thousand points, not a 1e6 Monte Carlo.
  if (!spec.pareto.empty()) {
    if (unique.size() <= 20000) s["pareto"] = {{"figures", spec.pareto}, {"set", pareto_set(spec, unique)}};
    else s["pareto"] = {{"figures", spec.pareto}, {"skipped", "more than 20000 rows"}};
  }
  return s;
}

}  // namespace amb::codec
