#include "daemon/storage/run_spectra.hpp"

#include <cstring>
#include <stdexcept>

namespace amb::daemon {

using nlohmann::json;

bool insert_spectrum(Database& db, std::int64_t run_id, const json& meta, const std::vector<float>& data) {
  const std::int64_t bins = meta.at("bins").get<std::int64_t>(), planes = meta.at("planes").get<std::int64_t>();
  if (static_cast<std::int64_t>(data.size()) != planes * (2 * bins + 1))
    throw std::invalid_argument("insert_spectrum: data is not planes x (2 bins + 1)");
  Blob blob(data.size() * sizeof(float));
  std::memcpy(blob.data(), data.data(), blob.size());
  return db.exec_changes(
             "INSERT OR IGNORE INTO run_spectra(run_id, row_index, t_s, speed_rpm, df_hz, bins, planes, data) "
             "VALUES (?,?,?,?,?,?,?,?)",
             {run_id, meta.at("index").get<std::int64_t>(), meta.at("t_s").get<double>(),
              meta.at("speed_rpm").get<double>(), meta.at("df_hz").get<double>(), bins, planes, std::move(blob)}) > 0;
}

std::vector<StoredSpectrum> run_spectra(Database& db, std::int64_t run_id) {
  std::vector<StoredSpectrum> out;
  for (const auto& r : db.query("SELECT row_index, t_s, speed_rpm, df_hz, bins, planes, data FROM run_spectra "
                                "WHERE run_id = ? ORDER BY row_index",
                                {run_id})) {
    StoredSpectrum s;
    s.index = r.values.at("row_index").get<int>();
    s.t_s = r.values.at("t_s").get<double>();
    s.speed_rpm = r.values.at("speed_rpm").get<double>();
    s.df_hz = r.values.at("df_hz").get<double>();
    s.bins = r.values.at("bins").get<int>();
    s.planes = r.values.at("planes").get<int>();
    const Blob* b = r.blob("data");
    if (b) {
      s.amplitude_m.resize(b->size() / sizeof(float));
      std::memcpy(s.amplitude_m.data(), b->data(), s.amplitude_m.size() * sizeof(float));
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace amb::daemon
