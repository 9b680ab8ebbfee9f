#!/usr/bin/env python3
"""Writes schema/openapi.json (the machine-readable form of docs/API.md).

The checked-in JSON is what ambd serves and what the tests check against the
router (every documented path answers, every route is documented); this script
is only the convenient way to edit it: change it, run it, commit both.
"""
import json
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

def ref(name):
    return {"$ref": f"#/components/schemas/{name}"}

def body(schema, required=True):
    return {"required": required, "content": {"application/json": {"schema": schema}}}

def ok(desc, schema=None, status="200", ctype="application/json"):
    r = {"description": desc}
    if schema is not None:
        r["content"] = {ctype: {"schema": schema}}
    return {status: r}

PROBLEM = {"description": "problem details (RFC 9457)", "content": {"application/problem+json": {"schema": ref("Problem")}}}
RETRY = {"description": "the run queue is full (--max-queued-runs): problem details, and Retry-After in seconds",
         "headers": {"Retry-After": {"schema": {"type": "integer", "minimum": 1}}},
         "content": {"application/problem+json": {"schema": ref("Problem")}}}

def errors(*codes):
    return {str(c): PROBLEM for c in codes}

def op(summary, responses, *, params=None, request=None, secured=True, idempotent=False, tag=None):
    o = {"summary": summary, "responses": responses}
    if tag:
        o["tags"] = [tag]
    p = list(params or [])
    if idempotent:
        p.append({"$ref": "#/components/parameters/IdempotencyKey"})
    if p:
        o["parameters"] = p
    if request:
        o["requestBody"] = request
    if not secured:
        o["security"] = []
    return o

ID = {"$ref": "#/components/parameters/Id"}
LIMIT = {"$ref": "#/components/parameters/Limit"}
CURSOR = {"$ref": "#/components/parameters/Cursor"}

def q(name, schema, desc):
    return {"name": name, "in": "query", "required": False, "schema": schema, "description": desc}

paths = {
    "/api/v1/health": {"get": op("liveness: version, rig lifecycle, database", {**ok("ok", ref("Health"))}, secured=False, tag="service")},
    "/api/v1/openapi.json": {"get": op("this document", ok("the OpenAPI 3 document", {"type": "object"}), secured=False, tag="service")},
    "/api/v1/whoami": {"get": op("the caller's role", {**ok("role", {"type": "object", "properties": {"role": {"enum": ["viewer", "operator"]}, "auth": {"type": "boolean"}}}), **errors(401)}, tag="service")},
    "/api/v1/rig": {"get": op("live rig state", {**ok("rig state", ref("RigState")), **errors(401)}, tag="rig")},
    "/api/v1/rig/commands": {"post": op("levitate, stop (ramp), emergency_stop, set speed, clear a fault", {**ok("rig state after the command", ref("RigState")), **errors(400, 401, 403, 409, 413, 415, 422)},
        request=body(ref("RigCommand")), idempotent=True, tag="rig")},
    "/api/v1/models": {
        "get": op("list models (newest first)", {**ok("page", ref("Page")), **errors(400, 401)}, params=[LIMIT, CURSOR], tag="models"),
        "post": op("create a model from a preset or a rotor description", {**ok("the model", ref("Model"), "201"), **errors(400, 401, 403, 413, 415, 422)},
                   request=body(ref("ModelCreate")), idempotent=True, tag="models")},
    "/api/v1/models/{id}": {"get": op("one model with its rotor", {**ok("model", ref("Model")), **errors(401, 404)}, params=[ID], tag="models")},
    "/api/v1/models/{id}/modes": {"get": op("natural frequencies and modes (amb modes); compute lane", {**ok("modes", {"type": "object"}), **errors(400, 401, 404, 422, 503)},
        params=[ID, q("speed_rpm", {"type": "number", "minimum": 0, "maximum": 30000}, "shaft speed"), q("count", {"type": "integer", "minimum": 1, "maximum": 64}, "number of modes")], tag="models")},
    "/api/v1/models/{id}/campbell": {"get": op("closed-loop Campbell diagram with the PID (amb campbell-cl, paper Fig. 9); compute lane", {**ok("campbell", {"type": "object"}), **errors(400, 401, 404, 422, 503)},
        params=[ID, q("max_rpm", {"type": "number", "default": 12000, "maximum": 30000}, "top speed"), q("points", {"type": "integer", "default": 61, "minimum": 2, "maximum": 400}, "speed points")], tag="models")},
    "/api/v1/controllers": {
        "get": op("list controllers (newest first)", {**ok("page", ref("Page")), **errors(400, 401)}, params=[LIMIT, CURSOR], tag="controllers"),
        "post": op("upload a controller file", {**ok("the controller", ref("Controller"), "201"), **errors(400, 401, 403, 413, 415, 422)},
                   request=body({"$ref": "https://amb-rig.local/schema/controller.schema.json"}), idempotent=True, tag="controllers")},
    "/api/v1/controllers/{id}": {"get": op("one controller with its file", {**ok("controller", ref("Controller")), **errors(401, 404)}, params=[ID], tag="controllers")},
    "/api/v1/controllers/{id}/activate": {"post": op("check on the running rig profile (speed range, timing), then swap it in (bumpless, trial window)",
        {**ok("rig state with the new active controller and activation_check", ref("RigState")), **errors(400, 401, 403, 404, 415, 422, 429),
         "409": {"description": "refused (unstable, ISO 14839-3 zone D, delay margin) or needs an override (zone C, margin floor), rig owned by a run, or the loop not accepting",
                 "content": {"application/problem+json": {"schema": ref("ActivationRefused")}}}},
        params=[ID], request=body({"$ref": "https://amb-rig.local/schema/api_activate.schema.json"}, required=False), idempotent=True, tag="controllers")},
    "/api/v1/activations/{id}": {"get": op("one activation job: state, checks, override", {**ok("activation", {"type": "object"}), **errors(401, 404)}, params=[ID], tag="rig")},
    "/api/v1/rig/profile": {
        "get": op("the rig profile activation checks use", {**ok("profile", {"type": "object"}), **errors(401)}, tag="rig"),
        "put": op("replace it: a validation run's model, a rig_profile document, or reset", {**ok("profile", {"type": "object"}), **errors(400, 401, 403, 404, 409, 415, 422)},
                  request=body({"$ref": "https://amb-rig.local/schema/api_rig_profile.schema.json"}), tag="rig")},
    "/api/v1/events": {"get": op("the rig's event log (trips, fallbacks, swaps, overrides, commands), newest first", {**ok("page", ref("Page")), **errors(400, 401)},
        params=[LIMIT, CURSOR, q("severity", {"enum": ["info", "warning", "alarm"]}, "at least this severity")], tag="rig")},
    "/api/v1/runs": {
        "get": op("list runs (newest first)", {**ok("page", ref("Page")), **errors(400, 401)},
                  params=[LIMIT, CURSOR, q("state", {"enum": ["queued", "running", "completed", "aborted", "failed", "interrupted"]}, "filter")], tag="runs"),
        "post": op("start a run of any registered kind", {"202": {"description": "accepted; Location: /api/v1/runs/{id}", "headers": {"Location": {"schema": {"type": "string"}}},
                                                                   "content": {"application/json": {"schema": ref("Run")}}},
                                                           **errors(400, 401, 403, 409, 413, 415, 422, 503), "429": RETRY},
                   request=body(ref("RunStart")), idempotent=True, tag="runs")},
    "/api/v1/runs/{id}": {"get": op("state, progress, params, provenance", {**ok("run", ref("Run")), **errors(401, 404)}, params=[ID], tag="runs")},
    "/api/v1/runs/{id}/abort": {"post": op("abort (state becomes aborted)", {"202": {"description": "aborted", "content": {"application/json": {"schema": ref("Run")}}}, **errors(401, 403, 404, 409, 415)},
        params=[ID], idempotent=True, tag="runs")},
    "/api/v1/runs/{id}/resume": {"post": op("continue an interrupted, aborted or failed frf run: a new run (Location) that keeps its committed points and measures the rest",
        {"202": {"description": "the new run, queued", "content": {"application/json": {"schema": ref("Run")}}}, **errors(401, 403, 404, 409, 415, 503), "429": RETRY},
        params=[ID], idempotent=True, tag="runs")},
    "/api/v1/runs/{id}/result": {"get": op("the run function's JSON output, or its main table as CSV",
        {"200": {"description": "result", "content": {"application/json": {"schema": {}}, "text/csv": {"schema": {"type": "string"}}}}, **errors(400, 401, 404, 409)},
        params=[ID, q("format", {"enum": ["json", "csv"], "default": "json"}, "json or csv")], tag="runs")},
    "/api/v1/runs/{id}/points": {"get": op("committed result rows in order", {**ok("page of {seq, row}", ref("PointPage")), **errors(400, 401, 404)},
        params=[ID, LIMIT, CURSOR], tag="runs")},
    "/api/v1/runs/{id}/samples": {"get": op("bulk telemetry samples kept by the run (kind record)",
        {"200": {"description": "CSV, or little-endian float32 rows [samples][channels] (headers X-Amb-Channels, X-Amb-Samples, X-Amb-T0-S; t_s relative to X-Amb-T0-S)",
                 "content": {"text/csv": {"schema": {"type": "string"}}, "application/octet-stream": {"schema": {"type": "string", "format": "binary"}}}},
         **errors(400, 401, 404)},
        params=[ID, q("format", {"enum": ["csv", "binary"], "default": "csv"}, "csv or binary")], tag="runs")},
    "/api/v1/stream": {"get": op("WebSocket: subscribe to telemetry and events (see docs/API.md); token by Authorization header or ?access_token= (on this upgrade only)",
        {"101": {"description": "switching protocols"}, **errors(401, 403, 404, 421, 429), "426": PROBLEM}, tag="stream")},
    "/api/v1/tokens": {"get": op("list bearer tokens: id, role, created, last used, revoked (never a secret)", {**ok("page", ref("TokenPage")), **errors(400, 401, 403, 429)},
        params=[LIMIT, CURSOR], tag="service")},
    "/api/v1/tokens/audit": {"get": op("failed token attempts, throttles, tokens created and revoked (newest first)", {**ok("page", ref("Page")), **errors(400, 401, 403, 429)},
        params=[LIMIT, CURSOR], tag="service")},
    "/api/v1/tokens/{id}/revoke": {"post": op("revoke a token (401 from then on; again is a no-op)", {**ok("the token", ref("Token")), **errors(401, 403, 404, 415, 429)},
        params=[ID], tag="service")},
}

hist = {"type": "object", "properties": {"p50": {"type": "number"}, "p99": {"type": "number"}, "max": {"type": "number"}}}
components = {
    "securitySchemes": {"bearer": {"type": "http", "scheme": "bearer", "description": "ambd token create --role viewer|operator; not needed without --auth on loopback"}},
    "parameters": {
        "Id": {"name": "id", "in": "path", "required": True, "schema": {"type": "integer", "minimum": 1}},
        "Limit": {"name": "limit", "in": "query", "required": False, "schema": {"type": "integer", "minimum": 1, "maximum": 500, "default": 50}},
        "Cursor": {"name": "cursor", "in": "query", "required": False, "schema": {"type": "string"}, "description": "opaque; next_cursor of the previous page"},
        "IdempotencyKey": {"name": "Idempotency-Key", "in": "header", "required": False, "schema": {"type": "string", "maxLength": 200},
                           "description": "a repeat with the same key and body answers the first (2xx) response; another body with the same key is 422"},
    },
    "schemas": {
        "Problem": {"type": "object", "required": ["type", "title", "status", "detail"], "properties": {
            "type": {"type": "string"}, "title": {"type": "string"}, "status": {"type": "integer"}, "detail": {"type": "string"},
            "pointer": {"type": "string", "description": "JSON pointer into the request body"}}},
        "ActivationRefused": {"allOf": [ref("Problem"), {"type": "object", "properties": {
            "reason": {"enum": ["unstable", "iso14839_zone_D", "loop_not_accepting"]},
            "checks": {"type": "object", "properties": {"stable": {"type": "boolean"}, "max_pole_modulus": {"type": "number"},
                       "poles": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}},
                       "iso14839_zone": {"type": "string"}, "zones": {"type": "array", "items": {"type": "object"}}}}}}]},
        "Health": {"type": "object", "properties": {"status": {"const": "ok"}, "version": {"type": "string"},
                   "rig": {"type": "object", "properties": {"lifecycle": {"type": "string"}}}, "database": {"type": "string"}}},
        "RigState": {"type": "object", "properties": {
            "lifecycle": {"enum": ["unconfigured", "configured", "levitated", "fault"]}, "fault": {"type": "string"},
            "faults": {"type": "array", "items": {"type": "string"}}, "speed_rpm": {"type": "number"}, "speed_command_rpm": {"type": "number"},
            "active_controller": {"type": "object", "properties": {"id": {"type": "integer"}, "name": {"type": "string"}}},
            "backend": {"enum": ["sim", "udp"]}, "run_id": {"type": "integer"},
            "rt": {"type": "object", "properties": {"ticks": {"type": "integer"}, "overruns": {"type": "integer"}, "missed_periods": {"type": "integer"},
                   "wake_latency_ns": hist, "compute_ns": hist, "policy": {"type": "object"}}},
            "telemetry_dropped": {"type": "integer"}}},
        "RigCommand": {"$ref": "https://amb-rig.local/schema/api_rig_command.schema.json"},
        "ModelCreate": {"$ref": "https://amb-rig.local/schema/api_model_create.schema.json"},
        "RunStart": {"$ref": "https://amb-rig.local/schema/api_run_start.schema.json"},
        "Model": {"type": "object", "properties": {"id": {"type": "integer"}, "name": {"type": "string"}, "created_at": {"type": "string"},
                  "rotor": {"$ref": "https://amb-rig.local/schema/rotor.schema.json"}, "hash": {"type": "string"}}},
        "Controller": {"type": "object", "properties": {"id": {"type": "integer"}, "name": {"type": "string"}, "kind": {"type": "string"},
                       "created_at": {"type": "string"}, "run_id": {"type": "integer"}, "hash": {"type": "string"},
                       "file": {"$ref": "https://amb-rig.local/schema/controller.schema.json"}}},
        "Run": {"type": "object", "properties": {
            "id": {"type": "integer"}, "kind": {"type": "string"},
            "state": {"enum": ["queued", "running", "completed", "aborted", "failed", "interrupted"]},
            "progress": {"type": "object", "properties": {"done": {"type": "number"}, "total": {"type": "number"}, "fraction": {"type": "number"}, "eta_s": {"type": ["number", "null"]}}},
            "created_at": {"type": "string"}, "started_at": {"type": ["string", "null"]}, "finished_at": {"type": ["string", "null"], "description": "null until the run ends; stays null for an interrupted run (nobody saw it end)"},
            "last_heartbeat_at": {"type": ["string", "null"], "description": "the last time the daemon running it said it was alive (every 100 ms while running)"},
            "resumed_from_run_id": {"type": "integer"}, "resumed_by_run_id": {"type": "integer"},
            "params": {"type": "object"}, "provenance": {"type": "object"}, "error": {"type": "object"},
            "model_id": {"type": "integer"}, "controller_id": {"type": "integer"}, "frf_run_id": {"type": "integer"},
            "result_controller_id": {"type": "integer"}, "has_result": {"type": "boolean"}}},
        "Page": {"type": "object", "properties": {"items": {"type": "array", "items": {"type": "object"}}, "next_cursor": {"type": ["string", "null"]}}},
        "Token": {"type": "object", "properties": {"id": {"type": "integer"}, "role": {"enum": ["viewer", "operator"]}, "created_at": {"type": "string"},
                  "last_used_at": {"type": ["string", "null"]}, "revoked_at": {"type": ["string", "null"]}, "revoked": {"type": "boolean"}}},
        "TokenPage": {"type": "object", "properties": {"items": {"type": "array", "items": ref("Token")}, "next_cursor": {"type": ["string", "null"]}}},
        "PointPage": {"type": "object", "properties": {"items": {"type": "array", "items": {"type": "object", "properties": {"seq": {"type": "integer"}, "row": {"type": "object"}}}},
                      "next_cursor": {"type": ["string", "null"]}}},
    },
}

doc = {
    "openapi": "3.1.0",
    "info": {"title": "ambd", "version": "0.1.0", "description": "Supervisory daemon of the AMB flexible-rotor rig. Human summary: docs/API.md. "
             "Every route may also answer 400 (unparsable request), 414 (target over 8 KiB), 431 (headers over 16 KiB), 421 (Host not loopback nor allowed), "
             "403 (a browser Origin not the daemon's own nor allowed), 415 (a POST without Content-Type: application/json), 429 (too many failed tokens; Retry-After) "
             "and, on the compute lane, 503 (queue full or waited too long; Retry-After), all as problem+json."},
    "servers": [{"url": "http://127.0.0.1:8080"}],
    "security": [{"bearer": []}],
    "paths": paths,
    "components": components,
}
with open(os.path.join(ROOT, "schema", "openapi.json"), "w") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")
