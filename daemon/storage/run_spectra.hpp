// A run-up's full spectra in SQLite (migrations/0006_run_spectra.sql): one
// row per tracking block, the amplitudes as a float32 BLOB. The cascade view
// reads them back whole; a 60 s run-up has ~1,200 rows of ~1.2 kB.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "daemon/storage/database.hpp"

namespace amb::daemon {

struct StoredSpectrum {
  int index = 0;
  double t_s = 0, speed_rpm = 0, df_hz = 0;
  int bins = 0, planes = 0;
  std::vector<float> amplitude_m;  ///< planes x (2 bins + 1), plane-major
};

/// Stores one block's spectra (meta: index, t_s, speed_rpm, df_hz, bins,
/// planes; data planes x (2 bins + 1)) unless the run has that row already.
/// std::invalid_argument when data's size does not match. Own transaction.
bool insert_spectrum(Database& db, std::int64_t run_id, const nlohmann::json& meta, const std::vector<float>& data);

/// The run's spectra by row index.
std::vector<StoredSpectrum> run_spectra(Database& db, std::int64_t run_id);

}  // namespace amb::daemon
