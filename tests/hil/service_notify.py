#!/usr/bin/env python3
"""ctest hil_service_notify: `foresight run` as systemd runs it (Type=notify), against sim-hil on
the wall clock over CAN over UDP. A stand-in notify socket must get READY=1 once the cycle runs and
WATCHDOG=1 while it runs; after bring-up the controller holds for the operator's go (no home move,
no action) until SIGUSR2, then retrieves the target; STOPPING=1 at the end.
Usage: service_notify.py FORESIGHT SIM_YAML ROBOT_YAML SCENE PORT_BASE WORK_DIR"""
import os, signal, socket, subprocess, sys, threading, time

foresight, sim_yaml, robot_yaml, scene, base, work = sys.argv[1:7]
base = int(base)
os.makedirs(work, exist_ok=True)
segment = f"/foresight-svc-camera-{base}"
notify_path = os.path.join(work, "notify.sock")
if os.path.exists(notify_path):
    os.unlink(notify_path)
notify = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
notify.bind(notify_path)
notify.settimeout(0.1)
received = []  # (seconds since start, datagram)
t0 = time.monotonic()


def fail(why):
    print("FAIL:", why)
    for name in ("ctl.log", "sim.log"):
        path = os.path.join(work, name)
        if os.path.exists(path):
            print(f"--- {name} (last lines)")
            print("".join(open(path).readlines()[-15:]))
    sys.exit(1)


def drain(seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            received.append((time.monotonic() - t0, notify.recv(256).decode()))
        except socket.timeout:
            pass


def log():
    return open(os.path.join(work, "ctl.log")).read()


sim = subprocess.Popen([foresight, "sim-hil", "--config", sim_yaml, "--scenario", scene, "--wall-clock", "--max-s", "600",
                        "--can", f"udp:{base}:127.0.0.1:{base + 1}", "--camera-segment", segment],
                       stdout=open(os.path.join(work, "sim.log"), "w"), stderr=subprocess.STDOUT)
env = dict(os.environ, NOTIFY_SOCKET=notify_path, WATCHDOG_USEC="400000")
env.pop("WATCHDOG_PID", None)
ctl = subprocess.Popen([foresight, "run", "--config", robot_yaml, "--can", f"udp:{base + 1}:127.0.0.1:{base}",
                        "--camera-segment", segment, "--budget-ms", "100", "--threads", "1"],
                       stdout=open(os.path.join(work, "ctl.log"), "w"), stderr=subprocess.STDOUT, env=env)
try:
    # Bring-up, then the hold: READY=1 and the watchdog, but no move until the go.
    for _ in range(600):
        drain(0.1)
        if "waiting for the operator's go" in log() or ctl.poll() is not None:
            break
    if "waiting for the operator's go" not in log():
        fail("the controller did not hold for the operator's go after bring-up")
    drain(2.0)
    states = [d for _, d in received]
    if not any(d.startswith("READY=1") for d in states):
        fail(f"no READY=1 from the controller (got {states[:5]})")
    pets = sum(1 for d in states if d == "WATCHDOG=1")
    if pets < 3:
        fail(f"{pets} WATCHDOG=1 in 2 s of holding with WatchdogSec 0.4 s")
    if "moving home" in log() or "action 1" in log():
        fail("the arm moved before the operator's go")
    # The go: home, then the mission.
    ctl.send_signal(signal.SIGUSR2)
    # The manager keeps reading while the mission runs, as systemd does.
    done = threading.Event()
    reader = threading.Thread(target=lambda: [drain(0.2) for _ in iter(done.is_set, True)])
    reader.start()
    try:
        rc = ctl.wait(timeout=240)
    except subprocess.TimeoutExpired:
        done.set()
        reader.join()
        fail("the mission did not end within 240 s after the go")
    drain(0.3)
    done.set()
    reader.join()
    if "operator's go: moving home" not in log():
        fail("no 'operator's go' line after SIGUSR2")
    if rc != 0 or "retrieved after" not in log():
        fail(f"the controller exited with {rc} without retrieving the target")
    if received[-1][1] != "STOPPING=1":
        fail(f"the last datagram was {received[-1][1]!r}, not STOPPING=1")
    pets = sum(1 for _, d in received if d == "WATCHDOG=1")
    print(f"PASS: READY=1, {pets} WATCHDOG=1, held until SIGUSR2, "
          f"{[l for l in log().splitlines() if l.startswith('retrieved after')][0]}, STOPPING=1")
finally:
    for p in (ctl, sim):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
