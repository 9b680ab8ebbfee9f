#!/usr/bin/env python3
"""Activation on hardware judges the rotor that runs (issue 13): ambd --io udp
with a rig peer, once without --rig-model (the nominal paper rig, with a
warning) and once with a lab's own rotor -- the paper rotor with its disk
twice as heavy -- as --rig-model.

What it shows, against numbers the daemon did not produce:
  - GET /api/v1/rig/profile reports io "udp", the operator model and exactly
    the rotor given;
  - the activation check's own report of the FEM it assembled differs between
    the two daemons by the disk mass added (0.360362278 kg, the paper rig's
    updated disk, docs/PAPER_RIG.md) to 1e-9 kg (the sum of element masses is
    exact in double precision to far better than that);
  - the check's verdict comes from that rotor: its closed-loop poles differ.
"""
import argparse
import copy
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, wait_until  # noqa: E402

ARGS = None
TMP = None
J = {"Content-Type": "application/json"}


def free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Peer:
    """amb_rig_peer on loopback, playing the simulated paper rig."""

    def __init__(self):
        self.port = free_udp_port()
        self.proc = subprocess.Popen([ARGS.rig_peer, "--port", str(self.port), "--plant", "paper-rig", "--quiet"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(0.3)
        assert self.proc.poll() is None, self.proc.stderr.read()

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=10)
        self.proc.stderr.close()


def udp_daemon(tag, peer, extra=()):
    return Daemon(ARGS.ambd, os.path.join(TMP, tag + ".sqlite"),
                  ["--io", "udp", "--peer-port", str(peer.port), *extra])


def check_of(d, controller_id):
    """Activates the controller and returns the activation's checks (whatever the verdict)."""
    st, _, r = d.http("POST", "/api/v1/controllers/%d/activate" % controller_id, {}, headers=J)
    assert st in (200, 409), (st, r)
    job = d.http("GET", "/api/v1/activations/%d" % r["activation_id"])[2]
    return job["checks"]


def safe_pid_id(d):
    return d.http("GET", "/api/v1/rig")[2]["active_controller"]["id"]


class UdpProfile(unittest.TestCase):
    def test_checks_use_the_rotor_of_the_rig_model(self):
        peer = Peer()
        try:
            nominal = udp_daemon("nominal", peer)
            try:
                prof_a = nominal.http("GET", "/api/v1/rig/profile")[2]
                self.assertEqual(prof_a["io"], "udp")
                self.assertEqual(prof_a["source"], "nominal")
                checks_a = check_of(nominal, safe_pid_id(nominal))
            finally:
                nominal.stop()

            rotor = copy.deepcopy(prof_a["rotor"])
            added = rotor["disks"][0]["mass_kg"]
            rotor["disks"][0]["mass_kg"] = 2 * added
            model_path = os.path.join(TMP, "lab_rotor.json")
            with open(model_path, "w") as fh:
                json.dump({"name": "lab rotor B (disk x2)", "rotor": rotor}, fh)
            lab = udp_daemon("lab", peer, ["--rig-model", model_path])
            try:
                prof_b = lab.http("GET", "/api/v1/rig/profile")[2]
                self.assertEqual(prof_b["io"], "udp")
                self.assertEqual(prof_b["source"], "operator model")
                self.assertEqual(prof_b["name"], "lab rotor B (disk x2)")
                self.assertEqual(prof_b["rotor"]["disks"], rotor["disks"])
                checks_b = check_of(lab, safe_pid_id(lab))
            finally:
                lab.stop()
        finally:
            peer.stop()
        pa, pb = checks_a["profile"], checks_b["profile"]
        print("nominal: %s, %.9f kg, max |z| %.6f; lab: %s, %.9f kg, max |z| %.6f" % (
            pa["name"], pa["rotor_mass_kg"], checks_a["max_pole_modulus"],
            pb["name"], pb["rotor_mass_kg"], checks_b["max_pole_modulus"]))
        self.assertEqual(pa["io"], "udp")
        self.assertEqual(pb["name"], "lab rotor B (disk x2)")
        self.assertAlmostEqual(pb["rotor_mass_kg"] - pa["rotor_mass_kg"], added, delta=1e-9)
        self.assertNotEqual(checks_a["max_pole_modulus"], checks_b["max_pole_modulus"])


def setUpModule():
    global TMP
    TMP = tempfile.mkdtemp(prefix="ambd_udp_")


def tearDownModule():
    shutil.rmtree(TMP, ignore_errors=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ap.add_argument("--rig-peer", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])
