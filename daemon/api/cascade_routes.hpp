// The full-spectrum cascade of a run-up over REST (issue 16): the spectra its
// tracker computed per block (numerics/campaign/full_spectrum.hpp), stored as
// float32 BLOBs (daemon/storage/run_spectra.hpp), read back as JSON or as the
// raw float32 amplitudes.
#pragma once

#include <map>
#include <string>

#include "daemon/api/http_types.hpp"

namespace amb::daemon {

struct Services;

/// GET /api/v1/runs/{id}/cascade?plane=amb1|disk|amb2|all&format=json|binary.
/// JSON: {run_id, planes, rows: [{index, t_s, speed_rpm, df_hz, bins, amplitude_m: {plane: [k = -bins..bins]}}]}.
/// binary: little-endian float32, per row in order [index, t_s, speed_rpm, df_hz, bins] then the chosen
/// planes' 2 bins + 1 amplitudes each; headers X-Amb-Rows, X-Amb-Planes, X-Amb-Row-Layout.
/// A run that kept no spectra (not a run-up) answers no rows; 404 when the run is unknown; 400 problem+json
/// for a bad plane or format.
Response run_cascade(const Request& req, Services& s, const std::map<std::string, std::string>& params);

}  // namespace amb::daemon
