#include "app/codec/runup_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

#include "app/codec/campaign_commands.hpp"
#include "app/codec/campaign_config.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"
#include "numerics/model/fem.hpp"
#include "rt/core/error.hpp"
#include "rt/core/units.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

bool on_a_node(const std::vector<double>& z, double p) {
  return std::any_of(z.begin(), z.end(), [p](double n) { return std::abs(n - p) < 1e-9; });
}

// The request's unbalance list at the true positions: the rig's mesh is split
// at each one between the rotor's own nodes (rig.extra_nodes_m), so it acts on
// a node of its own, never snapped. Mesh only, no assembly.
std::vector<model::Unbalance> listed_unbalance(const json& list, const model::RotorDescription& rotor,
                                               std::vector<double>& extra_nodes_m) {
  const auto own = model::mesh_node_positions(rotor);
  std::vector<double> z;
  for (size_t i = 0; i < list.size(); ++i) {
    const double p = list[i].at("position_m").get<double>();
    (void)model::nearest_node(own, p, "/unbalance/" + std::to_string(i) + "/position_m");  // on the shaft
    if (!on_a_node(own, p)) extra_nodes_m.push_back(p);
    z.push_back(p);
  }
  const auto split = model::mesh_node_positions(rotor, extra_nodes_m);
  std::vector<model::Unbalance> out;
  for (size_t i = 0; i < list.size(); ++i) {
    model::Unbalance u{model::nearest_node(split, z[i], ""), list[i].at("mass_eccentricity_kg_m").get<double>(),
                       list[i].value("phase_deg", 0.0) * kPi / 180, z[i]};
    out.push_back(u);
  }
  return out;
}

// The rig's unbalance: the request's list (each at its position), or
// unbalance_kg_m (default 1e-5) at the first disk.
std::vector<model::Unbalance> request_unbalance(const json& req, const model::RotorDescription& rotor,
                                                std::vector<double>& extra_nodes_m) {
  std::vector<model::Unbalance> out;
  if (req.contains("unbalance")) {
    for (const char* f : {"/unbalance_kg_m", "/unbalance_phase_deg"})
      if (req.contains(f + 1)) throw ConfigError(f, "give the unbalance either as unbalance_kg_m at the disk or as the unbalance list, not both");
    return listed_unbalance(req.at("unbalance"), rotor, extra_nodes_m);
  }
  const double me = req.value("unbalance_kg_m", 1e-5);
  if (me > 0) {
    const auto disks = model::disk_nodes(rotor);
    if (disks.empty()) throw ConfigError("/unbalance_kg_m", "the rotor has no disk to put it on");
    out.push_back({disks.front(), me, req.value("unbalance_phase_deg", 0.0) * kPi / 180});
  }
  return out;
}

}  // namespace

RunupJob runup_job_from_json(const json& req, std::optional<campaign::SimRig> rig) {
  validate_schema("runup_request", req);
  RunupJob job;
  job.plan = checked_runup_plan(req);
  job.live = req.value("live", false);
  if (req.contains("table3_at_rpm")) job.table3_at_rpm = req.at("table3_at_rpm").get<std::vector<double>>();
  if (job.live) {
    if (req.contains("controller"))
      throw ConfigError("/controller", "a live campaign uses the rig's active controller: activate it first");
    for (const char* f : {"/unbalance_kg_m", "/unbalance"})
      if (req.contains(f + 1)) throw ConfigError(f, "the live rig has its own unbalance");
    return job;
  }
  const auto rotor = campaign_rotor(req);
  job.rig = rig ? std::move(*rig) : simulated_rig(rotor, req.value("rig", json::object()), request_controller(req));
  job.rig->backend.extra_nodes_m.clear();
  job.rig->backend.plant.unbalance = request_unbalance(req, rotor, job.rig->backend.extra_nodes_m);
  job.unbalance = job.rig->backend.plant.unbalance;
  job.rotor = rotor;
  return job;
}

namespace {

// The row's full spectra, planes one after the other (amb1, disk, amb2), as
// one blob: a line of the cascade.
void emit_spectrum(const RunContext& ctx, const campaign::RunupRow& row) {
  std::vector<float> data;
  for (const auto& s : row.spectrum) data.insert(data.end(), s.amplitude_m.begin(), s.amplitude_m.end());
  ctx.emit_blob({{"kind", "full_spectrum"}, {"index", row.index}, {"t_s", row.t_s}, {"speed_rpm", row.speed_rpm},
                 {"df_hz", row.spectrum[0].df_hz}, {"bins", row.spectrum[0].bins}, {"planes", 3}},
                data);
}

}  // namespace

json run_runup_job(const RunupJob& job, const RunContext& ctx, const std::vector<double>* baseline_rpm) {
  const campaign::RunupConfig& c = job.plan.config;
  if (job.live && ctx.rig == nullptr) throw ConfigError("/live", "only ambd has a live rig; the CLI simulates its own");
  const auto t0 = std::chrono::steady_clock::now();
  const auto on_row = [&](const campaign::RunupRow& row) {
    if (ctx.blob && row.spectrum[0].bins > 0) emit_spectrum(ctx, row);  // stored before the row is heard of
    ctx.emit(runup_row_json(row));
    ctx.report(row.speed_rpm, c.max_rpm);
  };
  campaign::RunupResult r;
  try {
    r = job.live ? campaign::run_runup_on(*ctx.rig, job.plan, on_row, ctx.abort)
                 : campaign::run_runup(*job.rig, job.plan, on_row, ctx.abort);
  } catch (const campaign::CampaignAborted&) {
    throw RunAborted();
  }
  if (!job.live) ctx.report(c.max_rpm, c.max_rpm);
  if (!baseline_rpm && !job.table3_at_rpm.empty()) baseline_rpm = &job.table3_at_rpm;
  if (baseline_rpm) r.table3 = campaign::table3(r.rows, c, nullptr, baseline_rpm);
  json out = runup_result_json(r);
  if (baseline_rpm && !job.live) out["table3"]["at_baseline_resonances_rpm"] = *baseline_rpm;
  if (!job.live) {
    double total = 0;
    json list = json::array();
    // Where each acted: its node in the rig's (split) mesh, and whether the
    // mesh was split for it.
    const auto z = model::mesh_node_positions(job.rotor, job.rig->backend.extra_nodes_m);
    const auto own = model::mesh_node_positions(job.rotor);
    for (const auto& u : job.unbalance) {
      total += u.mass_eccentricity_kg_m;
      const double node_z = z[static_cast<size_t>(u.node)];
      list.push_back({{"position_m", u.position_m.value_or(node_z)}, {"mass_eccentricity_kg_m", u.mass_eccentricity_kg_m},
                      {"phase_deg", u.phase_rad * 180 / kPi}, {"applied", "node"}, {"node", u.node},
                      {"node_z_m", node_z}, {"mesh_split", !on_a_node(own, node_z)}});
    }
    out["unbalance_kg_m"] = total;
    out["unbalance"] = list;
  }
  out["accel_rpm_s"] = c.accel_rpm_s;
  out["max_rpm"] = c.max_rpm;
  out["low_speed_rpm"] = c.low_speed_rpm;
  out["elapsed_s"] = seconds_since(t0);
  out["rig"] = job.live ? json("live") : rig_truth_json(*job.rig);
  return out;
}

PreparedRun prepare_runup(const json& req) {
  auto job = std::make_shared<const RunupJob>(runup_job_from_json(req));
  return [job](const RunContext& ctx) { return run_runup_job(*job, ctx); };
}

json run_runup(const json& req, const RunContext& ctx) { return prepare_runup(req)(ctx); }

json runup_result_json(const campaign::RunupResult& r) {
  json speeds = json::array();
  json planes = json::object();
  for (int p = 0; p < 3; ++p) {
    json amp = json::array(), ph = json::array(), rad = json::array();
    for (const auto& row : r.rows) {
      amp.push_back(row.planes[static_cast<size_t>(p)].amp_m * 1e6);
      ph.push_back(row.planes[static_cast<size_t>(p)].phase_rad * 180 / kPi);
      rad.push_back(row.planes[static_cast<size_t>(p)].radius_m * 1e6);
    }
    planes[campaign::kPlaneNames[static_cast<size_t>(p)]] = {{"amp_um", amp}, {"phase_deg", ph}, {"radius_um", rad}};
  }
  for (const auto& row : r.rows) speeds.push_back(row.speed_rpm);
  json peaks = json::array();
  for (int p = 0; p < 3; ++p)
    for (const auto& pk : r.plane_peaks[static_cast<size_t>(p)]) {
      json j = to_json(pk);
      j["plane"] = campaign::kPlaneNames[static_cast<size_t>(p)];
      j["amp_um"] = pk.amplitude_m * 1e6;
      peaks.push_back(j);
    }
  json rows = json::array();
  for (const auto& t : r.table3) {
    auto opt = [](const std::optional<double>& v, double s) { return v ? json(*v * s) : json(nullptr); };
    rows.push_back({{"plane", t.plane}, {"low_um", t.low_m * 1e6}, {"first_um", opt(t.first_m, 1e6)},
                    {"first_rpm", opt(t.first_rpm, 1)}, {"second_um", opt(t.second_m, 1e6)},
                    {"second_rpm", opt(t.second_rpm, 1)}});
  }
  json resonances = json::array();
  for (const auto& pk : r.peaks) resonances.push_back(pk.speed_rpm);
  json orbits = json::array();
  for (const auto& o : r.orbits) {
    json op = json::object();
    for (int p = 0; p < 3; ++p) {
      json x = json::array(), y = json::array();
      for (double v : o.x_m[static_cast<size_t>(p)]) x.push_back(v * 1e6);
      for (double v : o.y_m[static_cast<size_t>(p)]) y.push_back(v * 1e6);
      op[campaign::kPlaneNames[static_cast<size_t>(p)]] = {{"x_um", x}, {"y_um", y}};
    }
    orbits.push_back({{"label", o.label}, {"speed_rpm", o.speed_rpm}, {"planes", op}});
  }
  return {{"speeds_rpm", speeds}, {"planes", planes}, {"peaks", peaks}, {"resonances_rpm", resonances},
          {"orbits", orbits},
          {"table3", {{"rows", rows}}},
          {"max_radius_um", {{"amb1", r.max_radius_m[0] * 1e6}, {"disk", r.max_radius_m[1] * 1e6}, {"amb2", r.max_radius_m[2] * 1e6}}},
          {"reached_rpm", r.reached_rpm}, {"ticks", r.ticks}, {"rig_time_s", r.rig_time_s}};
}

json runup_row_json(const campaign::RunupRow& row) {
  json planes = json::object();
  for (int p = 0; p < 3; ++p) {
    const auto& pr = row.planes[static_cast<size_t>(p)];
    planes[campaign::kPlaneNames[static_cast<size_t>(p)]] = {
        {"amp_um", pr.amp_m * 1e6}, {"phase_deg", pr.phase_rad * 180 / kPi}, {"radius_um", pr.radius_m * 1e6},
        {"x1x_um", {pr.x_m.real() * 1e6, pr.x_m.imag() * 1e6}}, {"y1x_um", {pr.y_m.real() * 1e6, pr.y_m.imag() * 1e6}}};
  }
  return {{"index", row.index}, {"t_s", row.t_s}, {"speed_rpm", row.speed_rpm}, {"planes", planes}};
}

}  // namespace amb::codec
