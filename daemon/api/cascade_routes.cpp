#include "daemon/api/cascade_routes.hpp"

#include <array>
#include <nlohmann/json.hpp>

#include "daemon/api/request_params.hpp"
#include "daemon/api/router.hpp"
#include "daemon/storage/run_spectra.hpp"

namespace amb::daemon {

using nlohmann::json;

namespace {

const std::array<std::string, 3> kCascadePlanes = {"amb1", "disk", "amb2"};

std::vector<int> chosen_planes(const Request& req) {
  const std::string p = choice_query(req, "plane", "all", {"all", "amb1", "disk", "amb2"});
  if (p == "all") return {0, 1, 2};
  for (int k = 0; k < 3; ++k)
    if (kCascadePlanes[static_cast<size_t>(k)] == p) return {k};
  return {};
}

const float* plane_data(const StoredSpectrum& s, int plane) {
  return s.amplitude_m.data() + static_cast<std::ptrdiff_t>(plane) * (2 * s.bins + 1);
}

Response cascade_binary(const std::vector<StoredSpectrum>& rows, const std::vector<int>& planes) {
  Response r;
  r.content_type = "application/octet-stream";
  json names = json::array();
  for (int p : planes) names.push_back(kCascadePlanes[static_cast<size_t>(p)]);
  for (const auto& s : rows) {
    const std::array<float, 5> head = {static_cast<float>(s.index), static_cast<float>(s.t_s),
                                       static_cast<float>(s.speed_rpm), static_cast<float>(s.df_hz),
                                       static_cast<float>(s.bins)};
    r.body.append(reinterpret_cast<const char*>(head.data()), sizeof head);
    for (int p : planes) r.body.append(reinterpret_cast<const char*>(plane_data(s, p)), sizeof(float) * (2 * s.bins + 1));
  }
  r.headers.emplace_back("X-Amb-Rows", std::to_string(rows.size()));
  r.headers.emplace_back("X-Amb-Planes", names.dump());
  r.headers.emplace_back("X-Amb-Row-Layout", "index,t_s,speed_rpm,df_hz,bins,then per plane 2 bins + 1 amplitudes");
  return r;
}

}  // namespace

Response run_cascade(const Request& req, Services& s, const std::map<std::string, std::string>& p) {
  const std::int64_t id = id_param(p);
  get_run_or_404(s, id);
  const std::vector<int> planes = chosen_planes(req);
  const std::string format = choice_query(req, "format", "json", {"json", "binary"});
  const auto rows = run_spectra(s.store.db(), id);
  if (format == "binary") return cascade_binary(rows, planes);
  json out = {{"run_id", id}, {"planes", json::array()}, {"rows", json::array()}};
  for (int k : planes) out["planes"].push_back(kCascadePlanes[static_cast<size_t>(k)]);
  for (const auto& sp : rows) {
    json amp = json::object();
    for (int k : planes) {
      const float* d = plane_data(sp, k);
      amp[kCascadePlanes[static_cast<size_t>(k)]] = std::vector<float>(d, d + 2 * sp.bins + 1);
    }
    out["rows"].push_back({{"index", sp.index}, {"t_s", sp.t_s}, {"speed_rpm", sp.speed_rpm}, {"df_hz", sp.df_hz},
                           {"bins", sp.bins}, {"amplitude_m", amp}});
  }
  return json_response(200, out);
}

}  // namespace amb::daemon
