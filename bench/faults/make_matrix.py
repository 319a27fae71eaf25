#!/usr/bin/env python3
# Writes bench/faults/matrix.json (run from the repository root): the fault matrix as data,
# generated so the per-message CAN rows stay uniform. Edit here, run, commit both.
import json
base = {
  "seed": 17,
  "duration_s": 90,
  "start": {"mile_marker": 70.5, "speed_mph": 50},
  "traffic": {"head": {"kind": "constant", "free_speed_mph": 45}, "vehicles": 0, "pilot": True, "initial_gap_s": 2.0},
  "vsl": {"mode": "schedule", "schedule": [{"t_s": 0, "gantry": g, "mph": 45} for g in range(73, 63, -1)]},
  "events": [{"kind": "main_on", "t_s": 1}, {"kind": "set", "t_s": 2}],
  "sensors": {"gps_noise_m": 0.5, "radar_noise_m": 0.1}
}
FRESH = "active vsl fresh"
E = []
def add(name, faults, expected, expect, events=None):
    e = {"name": name, "faults": faults, "expected": expected, "expect": expect}
    if events: e["events"] = events
    E.append(e)
W0, W1 = 30, 60
# --- the VSL feed
add("vsl_down", [{"kind": "vsl_down", "start_s": W0, "end_s": W1}],
    "The feed refuses connections for 30 s: after 3 failed fetches the VSL speed is stale and the setpoint falls back to the driver's set speed, ramped; back to the VSL speed at the first good fetch.",
    {"states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: connection refused", "VSL fetch works again"], "final_state": FRESH})
add("vsl_slow", [{"kind": "vsl_slow", "start_s": W0, "end_s": W1, "delay_s": 5}],
    "Every answer takes 5 s, past the 3 s fetch timeout: the fetches count as failed, the same fallback as a server that is down; late answers are counted and ignored.",
    {"states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: no answer within 3.0 s", "VSL fetch works again"], "counters_min": {"vsl_timeouts": 3}, "final_state": FRESH})
add("vsl_slow_1s", [{"kind": "vsl_slow", "start_s": W0, "end_s": W1, "delay_s": 1}],
    "Answers take 1 s, inside the fetch timeout: nothing changes, the VSL speed stays fresh.",
    {"only_states": [FRESH], "final_state": FRESH})
add("vsl_http_500", [{"kind": "vsl_error", "start_s": W0, "end_s": W1, "http_status": 500}],
    "The feed answers HTTP 500: three failed fetches make the VSL speed stale, the driver's set speed takes over (ramped), and the VSL speed returns after the fault.",
    {"states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: HTTP 500", "VSL fetch works again"], "counters_min": {"vsl_http_errors": 3}, "final_state": FRESH})
add("vsl_malformed", [{"kind": "vsl_malformed", "start_s": W0, "end_s": W1}],
    "The body is cut off halfway: each is refused as a whole (a parse error), three make the VSL speed stale; the set speed takes over, ramped.",
    {"states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: ", "VSL fetch works again"], "counters_min": {"vsl_parse_errors": 3}, "final_state": FRESH})
# --- GPS
add("gps_outage", [{"kind": "gps_outage", "start_s": W0, "end_s": 45}],
    "No fix for 15 s: after 2 s the firmware leaves VSL mode (no position: outside the corridor, the driver's set speed, ramped) and says so. When the fix returns, gps2vsl relearns the direction and is Idle until the next gantry's 0.15 mi threshold (the paper's state machine), so VSL mode resumes there, not at once.",
    {"states": ["active outside_corridor gps_lost"], "log": ["GPS lost: no fix for 2 s, leaving VSL mode", "GPS back"], "counters_min": {"gps_lost": 1}, "final_state": FRESH})
add("gps_jump_far", [{"kind": "gps_jump", "start_s": W0, "end_s": 45, "jump_north_m": 3000}],
    "The position jumps 3 km north, off the corridor: the firmware is outside the polygon and falls back to the driver's set speed (ramped), and returns to the VSL speed when the position does.",
    {"states": ["active outside_corridor idle"], "final_state": FRESH})
add("gps_jump_small", [{"kind": "gps_jump", "start_s": W0, "end_s": 45, "jump_north_m": 15}],
    "A 15 m jump (multipath) stays inside the corridor: the firmware keeps the VSL speed.",
    {"only_states": [FRESH], "final_state": FRESH})
# --- radar
add("radar_outage", [{"kind": "radar_outage", "start_s": W0, "end_s": 40}],
    "The radar reports nothing for 10 s: no lead, so no CBF; the VSL speed (at or below the lead's) keeps the gap; no collision, no state change (DSU_CRUISE still arrives).",
    {"only_states": [FRESH], "final_state": FRESH})
add("radar_ghost", [{"kind": "radar_ghost", "start_s": W0, "end_s": 33, "ghost_distance_m": 25}],
    "A ghost target 25 m ahead at the ego's speed for 3 s: the CBF brakes for it (the command limited to -3.5 m/s^2 and the jerk limit), then lets go; the setpoint keeps its ramp; no collision with the real lead.",
    {"cbf": True, "only_states": [FRESH], "final_state": FRESH})
# --- ACC_CONTROL lost: the car's cruise faults; the driver cycles the main switch and sets again.
REENGAGE = [{"kind": "main_on", "t_s": 1}, {"kind": "set", "t_s": 2}, {"kind": "main_off", "t_s": 40}, {"kind": "main_on", "t_s": 41}, {"kind": "set", "t_s": 43}]
add("acc_control_lost", [{"kind": "frame_drop", "message": "ACC_CONTROL", "start_s": W0, "end_s": 32}],
    "ACC_CONTROL does not reach the car for 2 s: its cruise faults after 1 s (the plant says why); the firmware sees CRUISE_STATE drop and stops commanding (controls not allowed, the ramp on the measured speed); after main off/on and SET it re-engages through the 1 s engage hold with the ramp starting at the measured speed.",
    {"cruise_log": ["cruise: faulted (ACC_CONTROL missing for 1.0 s)", "cruise: engaged"], "states": ["cruise_not_engaged controls_not_allowed fresh", "engage_hold vsl fresh"], "final_state": FRESH},
    events=REENGAGE)
# --- CAN faults on each input the firmware reads
MSGS = {"SPEED": ("stale_speed", True), "PCM_CRUISE": ("stale_cruise", True), "PCM_CRUISE_2": ("stale_cruise", True),
        "DSU_CRUISE": ("stale_lead", False), "BRAKE_MODULE": (None, False), "TRACK_A_0": (None, True)}
for m, (stale, checksum) in MSGS.items():
    low = m.lower()
    for p in (0.05, 0.2, 0.5):
        only = [FRESH]
        txt = f"{int(p*100)}% of {m} lost for 30 s: "
        if p < 0.5 or stale is None:
            why = {"BRAKE_MODULE": " (and BRAKE_MODULE has no staleness rule: without a fresh frame the brake counts as released; the car's own cruise state still says a press)",
                   "TRACK_A_0": " (a missed track update is a track a cycle older; lead selection drops a track only past lead.track_stale_s, and DSU_CRUISE still gives the lead)"}.get(m, "")
            txt += "the input never goes 10 cycles without a frame" + why + ", so nothing changes."
        else:
            only.append(stale + " vsl fresh")
            cycle_ms = {"SPEED": 20, "PCM_CRUISE": 30, "PCM_CRUISE_2": 30, "DSU_CRUISE": 200}[m]
            runs = 30000 / cycle_ms * 0.5 ** 11  # expected runs of 10 or more losses in a row
            txt += f"10 cycles in a row may be lost (expected {runs:.2f} times in 30 s at its {cycle_ms} ms cycle): then {stale} zeroes the command until the next frame, the setpoint keeps its ramp."
        add(f"drop{int(p*100)}_{low}", [{"kind": "frame_drop", "message": m, "start_s": W0, "end_s": W1, "probability": p}], txt,
            {"only_states": only, "final_state": FRESH})
    add(f"delay_{low}", [{"kind": "frame_delay", "message": m, "start_s": W0, "end_s": W1, "delay_s": 0.1}],
        f"Every {m} 100 ms late for 30 s: shorter than its staleness limit, so nothing changes.",
        {"only_states": [FRESH], "final_state": FRESH})
    add(f"duplicate_{low}", [{"kind": "frame_duplicate", "message": m, "start_s": W0, "end_s": W1, "probability": 0.5}],
        f"Half the {m} frames sent twice (same counter and checksum): harmless repeats, nothing changes.",
        {"only_states": [FRESH], "final_state": FRESH})
    if checksum:
        exp = {"counters_min": {"bad_checksum": 50}, "final_state": FRESH}
        if stale:
            exp["states"] = [stale + " vsl fresh"]
            txt = f"Every {m} corrupted (one bit flipped) for 5 s: each fails its checksum, is counted and ignored, so {m} goes stale and the command is zero ({stale}); back to active after."
        else:
            exp["only_states"] = [FRESH]
            txt = f"Every {m} corrupted for 5 s: each fails its checksum and is ignored; the track goes stale and lead selection goes on without it; no state change."
        add(f"corrupt_{low}", [{"kind": "frame_corrupt", "message": m, "start_s": W0, "end_s": 35}], txt, exp)
    else:
        add(f"corrupt_{low}", [{"kind": "frame_corrupt", "message": m, "start_s": W0, "end_s": 35, "probability": 0.2}],
            f"A fifth of {m} corrupted for 5 s. {m} has no checksum in the DBC, so a flipped bit is read as data: the firmware cannot tell; it must stay safe (no collision, ramp kept)" + (", and a flipped BRAKE_PRESSED reads as a brake press: controls not allowed (zero, the ramp on the measured speed), then the 1 s engage hold (the safe direction)." if m == "BRAKE_MODULE" else "; a garbled lead distance can only make the CBF brake or let go for a frame."),
            {"only_states": [FRESH] + (["brake_pressed controls_not_allowed fresh", "engage_hold vsl fresh"] if m == "BRAKE_MODULE" else []), "final_state": FRESH})
# --- pairs
add("pair_vsl_down+gps_outage", [{"kind": "vsl_down", "start_s": W0, "end_s": W1}, {"kind": "gps_outage", "start_s": 40, "end_s": 50}],
    "Feed down, then GPS lost inside it: fetch failures first, then GPS lost (both fall back to the set speed, ramped); VSL again only after both end.",
    {"states": ["active vsl_stale fetch_failures", "active outside_corridor gps_lost"], "log": ["VSL fetch failing: connection refused", "GPS lost: no fix for 2 s, leaving VSL mode"], "final_state": FRESH})
add("pair_vsl_500+acc_lost", [{"kind": "vsl_error", "start_s": W0, "end_s": W1}, {"kind": "frame_drop", "message": "ACC_CONTROL", "start_s": 35, "end_s": 37}],
    "HTTP 500 from the feed while the car's cruise faults: the set-speed fallback, then controls not allowed; after the driver re-engages, the engage hold, then the set speed until the feed recovers.",
    {"cruise_log": ["cruise: faulted (ACC_CONTROL missing for 1.0 s)"], "states": ["active vsl_stale fetch_failures", "cruise_not_engaged controls_not_allowed fetch_failures"], "log": ["VSL fetch failing: HTTP 500"], "final_state": FRESH},
    events=REENGAGE)
add("pair_gps_jump+vsl_malformed", [{"kind": "gps_jump", "start_s": W0, "end_s": 45, "jump_north_m": 3000}, {"kind": "vsl_malformed", "start_s": 35, "end_s": W1}],
    "Off the corridor by a GPS jump, then bad bodies from the feed: the set speed throughout, VSL again when both end.",
    {"states": ["active outside_corridor idle"], "final_state": FRESH})
add("pair_speed_drop20+radar_ghost", [{"kind": "frame_drop", "message": "SPEED", "start_s": W0, "end_s": W1, "probability": 0.2}, {"kind": "radar_ghost", "start_s": 40, "end_s": 43, "ghost_distance_m": 25}],
    "A lossy SPEED and a ghost target: the CBF brakes for the ghost, speed stays fresh, no collision.",
    {"cbf": True, "only_states": [FRESH], "final_state": FRESH})
add("pair_radar_outage+vsl_slow", [{"kind": "radar_outage", "start_s": W0, "end_s": 40}, {"kind": "vsl_slow", "start_s": W0, "end_s": W1, "delay_s": 5}],
    "No radar and a feed past its timeout: the set speed (ramped) without a lead; no collision.",
    {"states": ["active vsl_stale fetch_failures"], "log": ["VSL fetch failing: no answer within 3.0 s"], "final_state": FRESH})
add("pair_pcm_delay+speed_corrupt", [{"kind": "frame_delay", "message": "PCM_CRUISE", "start_s": W0, "end_s": W1, "delay_s": 0.1}, {"kind": "frame_corrupt", "message": "SPEED", "start_s": 40, "end_s": 45}],
    "Late PCM_CRUISE with a corrupted SPEED: stale_speed zeroes the command for the corruption, then active again.",
    {"states": ["stale_speed vsl fresh"], "counters_min": {"bad_checksum": 50}, "final_state": FRESH})
m = {"format": "sail.fault_matrix/1",
     "description": "Issue 17's fault matrix: each fault alone and a chosen set of pairs on one short base (50 mph at the start behind a 45 mph pilot, through the first gantries, 45 mph posted), each with its expected behaviour. Run: sail-bench faults. Fault windows 30-60 s unless said; checks look at 30 s to the last fault's end + settle_s.",
     "settle_s": 15, "base": base, "entries": E}
open('bench/faults/matrix.json', 'w').write(json.dumps(m, indent=1) + "\n")
print(len(E))
