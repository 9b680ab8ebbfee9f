"""Minimal clients for testing ambd: HTTP over http.client and a small
RFC 6455 WebSocket client (text frames, masking, ping/close), standard
library only, plus a helper that starts ambd on a free loopback port."""
import base64
import http.client
import json
import os
import socket
import struct
import subprocess
import time
import urllib.parse


class Daemon:
    """ambd --port 0 on a temporary database; url from its first stdout line."""

    def __init__(self, ambd, db, extra=(), env=None):
        self.proc = subprocess.Popen([ambd, "--port", "0", "--db", db, "--no-lock-memory",
                                      "--watchdog-overruns", "100000", *extra],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("ambd did not start: " + self.proc.stderr.read())
        self.url = json.loads(line)["listening"]
        u = urllib.parse.urlparse(self.url)
        self.host, self.port = u.hostname, u.port

    def stop(self, sig="term", timeout=20):
        if self.proc.poll() is None:
            if sig == "kill":
                self.proc.kill()
            else:
                self.proc.terminate()
            self.proc.wait(timeout=timeout)
        for f in (self.proc.stdout, self.proc.stderr):
            f.close()
        return self.proc.returncode

    def http(self, method, path, body=None, token=None, headers=None, raw=False):
        c = http.client.HTTPConnection(self.host, self.port, timeout=60)
        h = dict(headers or {})
        data = None
        if body is not None:
            data = body if isinstance(body, (bytes, str)) else json.dumps(body)
        if body is not None or method == "POST":  # ambd: every POST says JSON, also without a body (415)
            h.setdefault("Content-Type", "application/json")
        if token:
            h["Authorization"] = "Bearer " + token
        c.request(method, path, body=data, headers=h)
        r = c.getresponse()
        payload = r.read()
        c.close()
        if raw:
            return r.status, dict(r.getheaders()), payload
        ctype = r.getheader("Content-Type", "")
        parsed = json.loads(payload) if "json" in ctype and payload else payload.decode(errors="replace")
        return r.status, dict(r.getheaders()), parsed


class WebSocket:
    def __init__(self, host, port, path, headers=None, timeout=10):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        lines = [f"GET {path} HTTP/1.1", f"Host: {host}:{port}", "Upgrade: websocket", "Connection: Upgrade",
                 f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
        lines += [f"{k}: {v}" for k, v in (headers or {}).items()]
        self.sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        resp = b""
        while b"\r\n\r\n" not in resp:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("closed during handshake")
            resp += chunk
        head, self.buf = resp.split(b"\r\n\r\n", 1)
        self.status = int(head.split(b" ")[1])
        self.head = head.decode(errors="replace")

    def send_text(self, text):
        payload = text.encode()
        mask = os.urandom(4)
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)

    def send_json(self, obj):
        self.send_text(json.dumps(obj))

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        """Next text message (str); answers pings; None on close."""
        while True:
            b0, b1 = self._read(2)
            op, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._read(8))[0]
            payload = self._read(n)
            if op == 0x1:
                return payload.decode()
            if op == 0x8:
                return None
            if op == 0x9:  # ping -> pong
                mask = os.urandom(4)
                self.sock.sendall(struct.pack("!BB", 0x8A, 0x80 | len(payload)) + mask +
                                  bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def recv_json(self):
        t = self.recv()
        return None if t is None else json.loads(t)

    def close(self):
        try:
            mask = os.urandom(4)
            self.sock.sendall(struct.pack("!BB", 0x88, 0x80) + mask)
        except OSError:
            pass
        self.sock.close()


def wait_until(fn, timeout=30, interval=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = fn()
        if v:
            return v
        time.sleep(interval)
    raise TimeoutError("condition not met in %.1f s" % timeout)
