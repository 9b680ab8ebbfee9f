// amb_rig_peer: a stand-in for the rig controller of the udp backend.
//
// Runs UdpRigPeer (rt/io/udp_peer.hpp) over a PointMassRig (or, with
// --plant paper-rig, the simulated paper rig of rt/io/sim_backend.hpp) on the given
// address and port, so the daemon's udp backend can be exercised end to end
// on one machine without hardware:
//   amb_rig_peer --port 47000            # in one shell
//   (daemon configured with io=udp, peer 127.0.0.1:47000)
// Exit codes: 0 ok, 2 bad command line, 1 anything else (e.g. port taken).
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "rt/core/error.hpp"
#include "rt/io/point_mass_rig.hpp"
#include "rt/io/udp_peer.hpp"
#include "rt/loop/clock.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  using namespace amb::io;
  RigPeerOptions opt;
  try {
    opt = parse_rig_peer_options(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const amb::ConfigError& e) {
    std::fprintf(stderr, "amb_rig_peer: error: %s\n%s", e.what(), rig_peer_usage().c_str());
    return 2;
  }
  if (opt.help) {
    std::fputs(rig_peer_usage().c_str(), stdout);
    return 0;
  }
  try {
    PointMassRig point_mass;
    std::unique_ptr<SimBackend> sim;
    if (opt.plant == "paper-rig") sim = std::make_unique<SimBackend>(amb::codec::paper_rig_sim_config(amb::model::paper_rig()));
    amb::loop::IoBackend& plant = sim ? static_cast<amb::loop::IoBackend&>(*sim) : point_mass;
    UdpRigPeer peer(opt.peer, plant);
    peer.drop_sensor_frame(opt.drop_seq);
    peer.swap_sensor_frames(opt.swap_seq);
    peer.corrupt_crc_of(opt.corrupt_seq);
    peer.go_silent_from(opt.silent_from_seq);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    if (!opt.quiet)
      std::printf("amb_rig_peer: listening on %s:%u\n", opt.peer.local_address.c_str(),
                  static_cast<unsigned>(peer.local_port()));
    std::fflush(stdout);

    const std::int64_t start = amb::loop::monotonic_now_ns();
    const auto duration_ns = static_cast<std::int64_t>(opt.duration_s * 1e9);
    while (g_stop == 0 && (duration_ns == 0 || amb::loop::monotonic_now_ns() - start < duration_ns))
      peer.serve_once(opt.peer.stop_check_interval_ns);

    if (!opt.quiet) {
      const UdpRigPeerCounters c = peer.counters();
      std::printf(
          "amb_rig_peer: hellos=%llu currents=%llu sensors_sent=%llu bad_packets=%llu send_errors=%llu "
          "dropped=%llu swapped=%llu corrupted=%llu\n",
          static_cast<unsigned long long>(c.hellos), static_cast<unsigned long long>(c.currents),
          static_cast<unsigned long long>(c.sensors_sent), static_cast<unsigned long long>(c.bad_packets),
          static_cast<unsigned long long>(c.send_errors), static_cast<unsigned long long>(c.dropped),
          static_cast<unsigned long long>(c.swapped), static_cast<unsigned long long>(c.corrupted));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "amb_rig_peer: error: %s\n", e.what());
    return 1;
  }
}
