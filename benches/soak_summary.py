"""The figures and verdict of a soak (benches/soak.sh): reads the run's folder (node log, RSS
samples, the clients' RESULT lines, inspect/verify/rerun outputs, the exported command and
status CSVs), writes summary.json and summary.md into it, prints the markdown, and exits 1 if
any check failed:

  - every command sent was received (recorded on /flapwing/command) and answered (a
    CommandStatus of source `command` for each: the tuner's accepted, the injector's rejected),
    and every parameter change answered (SetParameters and its status);
  - the recording is finished, whole (`inspect --verify`), complete (the node's own count) and
    reruns to identical bytes (`replay --to-node`);
  - with --max-growth-mb: the node's peak RSS after warm-up minus its RSS at warm-up stays below it.

Memory slope: least squares over the samples after warm-up, kB per minute. The node's own
`<node>: memory` line on /diagnostics (recorded, exported) gives the same for the heap's bytes in
use (live data) and glibc's arenas, so a growth of the RSS can be told apart: live or allocator.

    python benches/soak_summary.py OUT --csv CSV_DIR --minutes M --warmup-min W [--max-growth-mb N]
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path


def result(path: Path):
    """The client's RESULT json (the last one), or None."""
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return None
    found = [l[len("RESULT "):] for l in lines if l.startswith("RESULT ")]
    return json.loads(found[-1]) if found else None


def results(path: Path):
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return []
    return [json.loads(l[len("RESULT "):]) for l in lines if l.startswith("RESULT ")]


def slope(points):
    """Least-squares slope (y per x) of [(x, y)], None with fewer than 2 points."""
    n = len(points)
    if n < 2:
        return None
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    return sum((x - mx) * (y - my) for x, y in points) / sxx if sxx > 0 else None


def memory(rss_file: Path, warmup_min: float):
    samples = []
    for line in rss_file.read_text().splitlines():
        parts = line.split()
        if len(parts) >= 2:
            samples.append((float(parts[0]), int(parts[1]), float(parts[2]) if len(parts) > 2 else None))
    after = [(t, kb) for t, kb, _ in samples if t >= warmup_min * 60.0]
    loads = [l for _, _, l in samples if l is not None]
    m = dict(samples=len(samples), first_kb=samples[0][1] if samples else None,
             peak_kb=max((kb for _, kb, _ in samples), default=None),
             load_median=sorted(loads)[len(loads) // 2] if loads else None,
             load_max=max(loads, default=None))
    if after:
        m.update(warmup_kb=after[0][1], end_kb=after[-1][1], peak_after_warmup_kb=max(kb for _, kb in after),
                 growth_after_warmup_kb=max(kb for _, kb in after) - after[0][1],
                 samples_after_warmup=len(after))
        s = slope([(t / 60.0, kb) for t, kb in after])
        m["slope_kb_per_min"] = round(s, 2) if s is not None else None
    return m


HEAP_KEYS = ("resident_bytes", "heap_in_use_bytes", "heap_free_held_bytes", "heap_arena_bytes")


def heap_memory(csv_dir: Path, warmup_min: float):
    """The node's `<node>: memory` diagnostics over the run: for each key, its value at the
    first message after warm-up, at the end, and the least-squares slope after warm-up (kB/min),
    the time counted from the first /diagnostics message."""
    p = csv_dir / "diagnostics.csv"
    if not p.exists():
        return None
    series = {k: [] for k in HEAP_KEYS}
    t0 = None
    with p.open(newline="") as f:
        for row in csv.DictReader(f):
            t = int(row["log_time_ns"]) / 1e9
            t0 = t if t0 is None else t0
            i = 0
            while f"status.{i}.name" in row and row[f"status.{i}.name"]:
                if row[f"status.{i}.name"].endswith(": memory"):
                    j = 0
                    while row.get(f"status.{i}.values.{j}.key"):
                        k = row[f"status.{i}.values.{j}.key"]
                        if k in series:
                            series[k].append(((t - t0) / 60.0, int(row[f"status.{i}.values.{j}.value"]) / 1024))
                        j += 1
                    break
                i += 1
    out = {}
    for k, pts in series.items():
        after = [(t, kb) for t, kb in pts if t >= warmup_min]
        if after:
            sl = slope(after)
            out[k] = dict(warmup_kb=round(after[0][1]), end_kb=round(after[-1][1]),
                          slope_kb_per_min=round(sl, 2) if sl is not None else None, samples=len(pts))
    return out or None


def node_summary(log: str):
    n = {}
    m = re.search(r"stopped after ([0-9.]+) s: (\d+) steps .*?RTF ([0-9.]+)\), (\d+) wingbeats", log)
    if m:
        n.update(wall_s=float(m[1]), steps=int(m[2]), rtf=float(m[3]), wingbeats=int(m[4]))
    m = re.search(r"published .*? command_status (\d+) ", log)
    if m:
        n["published_statuses"] = int(m[1])
    m = re.search(r"statuses retried (\d+), unsent (\d+)\); dropped samples (\d+) wingbeats (\d+) statuses (\d+) "
                  r"commands (\d+)", log)
    if m:
        n.update(statuses_retried=int(m[1]), statuses_unsent=int(m[2]), dropped_samples=int(m[3]),
                 dropped_wingbeats=int(m[4]), dropped_statuses=int(m[5]), dropped_commands=int(m[6]))
    m = re.search(r"refused commands (\d+); unread commands (\d+);", log)
    if m:
        n.update(refused_commands=int(m[1]), unread_commands=int(m[2]))
    m = re.search(r"command path \(since start\): (.*)", log)
    if m:
        pairs = m[1].split()
        n["command_path_max_ms"] = {k: float(v) for k, v in zip(pairs[::2], pairs[1::2])}
    n["panicked"] = "panicked" in log
    n["recording_complete"] = "complete: every message published or received is in the file" in log
    return n


def recorded_answers(csv_dir: Path):
    """Commands received and statuses by (source, accepted), from the exported CSVs."""
    out = dict(commands=0, statuses={})
    p = csv_dir / "flapwing_command.csv"
    if p.exists():
        with p.open(newline="") as f:
            out["commands"] = sum(1 for _ in f) - 1
    p = csv_dir / "flapwing_command_status.csv"
    if p.exists():
        with p.open(newline="") as f:
            for row in csv.DictReader(f):
                k = f"{row['source']}/{'accepted' if row['accepted'] == 'true' else 'rejected'}"
                if row["accepted"] != "true" and "queue full" in row["reason"]:
                    k += " (queue full)"
                out["statuses"][k] = out["statuses"].get(k, 0) + 1
    return out


def read(path: Path, default=""):
    try:
        return path.read_text().strip()
    except OSError:
        return default


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=Path)
    ap.add_argument("--csv", type=Path, required=True)
    ap.add_argument("--minutes", type=float, required=True)
    ap.add_argument("--warmup-min", type=float, required=True)
    ap.add_argument("--max-growth-mb", type=float)
    ap.add_argument("--commit", default="unknown")
    a = ap.parse_args()
    out = a.out

    tune, inject, churn = result(out / "tune.log"), result(out / "inject.log"), result(out / "churn.log")
    observers = results(out / "observe.log")
    node = node_summary(read(out / "node.log"))
    rec = recorded_answers(a.csv)
    mem = memory(out / "rss.txt", a.warmup_min)
    mem["heap"] = heap_memory(a.csv, a.warmup_min)
    try:
        insp = json.loads(read(out / "inspect.json", "{}") or "{}")
    except json.JSONDecodeError:
        insp = {}
    try:
        rerun = json.loads(read(out / "rerun.json", "{}") or "{}")
    except json.JSONDecodeError:
        rerun = {}
    # /usr/bin/time writes "Command exited with non-zero status N" first when the command fails.
    vt = read(out / "verify.time").splitlines()[-1:][0].split() if read(out / "verify.time") else []
    rt = read(out / "rerun.time").splitlines()[-1:][0].split() if read(out / "rerun.time") else []

    sent = (tune or {}).get("commands_sent", 0) + (inject or {}).get("sent", 0)
    st = rec["statuses"]
    queue_full = st.get("command/rejected (queue full)", 0)
    answered = st.get("command/accepted", 0) + st.get("command/rejected", 0) + queue_full
    s = dict(
        commit=a.commit, minutes=a.minutes, warmup_min=a.warmup_min,
        memory=mem, node=node, tuner=tune, injector=inject, churn=churn,
        observers=dict(started=len(observers) + read(out / "observe.log").count("KILLED"),
                       finished=len(observers), served=sum(1 for o in observers if o.get("states", 0) > 0)),
        commands=dict(sent=sent, received=rec["commands"], answered=answered,
                      accepted=st.get("command/accepted", 0), rejected=st.get("command/rejected", 0),
                      queue_full=queue_full,
                      parameter_statuses=st.get("parameter/accepted", 0) + st.get("parameter/rejected", 0),
                      statuses=st),
        recording=dict(bytes=int(read(out / "bag_bytes", "0") or 0), files=[f for f in read(out / "bag_files").split() if f.endswith(".mcap")],
                       finished=all(f.get("finished") is True for f in insp.get("files", [insp])) if insp else None,
                       messages=insp.get("messages"),
                       verify_exit=int(read(out / "verify.rc", "-1")),
                       verify_peak_mb=round(int(vt[0]) / 1024, 1) if vt else None,
                       rerun_exit=int(read(out / "rerun.rc", "-1")),
                       rerun_compared=sum(t.get("compared", 0) for t in rerun.get("topics", [])),
                       rerun_identical=sum(t.get("identical", 0) for t in rerun.get("topics", [])),
                       rerun_recorded=sum(t.get("recorded", 0) for t in rerun.get("topics", [])),
                       rerun_controls=rerun.get("controls_applied"),
                       rerun_peak_mb=round(int(rt[0]) / 1024, 1) if rt else None,
                       rerun_s=float(rt[1]) if len(rt) > 1 else None),
    )

    fails = []
    c = s["commands"]
    if not tune:
        fails.append("the tuner printed no result")
    else:
        # A tuner command refused for a full control ring was answered, but the tuner cannot
        # tell that rejection from the injector's: allowed up to the number of such refusals.
        lost = tune["commands_sent"] - tune["commands_answered"]
        if tune["commands_sent"] == 0 or lost > c["queue_full"]:
            fails.append(f"tuner commands in force {tune['commands_answered']}/{tune['commands_sent']} "
                         f"({c['queue_full']} refused for a full queue)")
        if tune["params_sent"] == 0 or tune["params_answered"] + tune["params_refused"] != tune["params_sent"]:
            fails.append(f"tuner parameters answered {tune['params_answered']}+{tune['params_refused']} refused "
                         f"of {tune['params_sent']}")
        if st.get("parameter/accepted", 0) != tune["params_sent"] - tune["params_refused"]:
            fails.append(f"accepted parameter statuses {st.get('parameter/accepted', 0)} != "
                         f"parameters set {tune['params_sent'] - tune['params_refused']}")
        if c["accepted"] > tune["commands_sent"]:
            fails.append(f"accepted command statuses {c['accepted']} > tuner commands {tune['commands_sent']}")
    if not inject or inject["sent"] == 0:
        fails.append("the injector printed no result or sent nothing")
    elif c["rejected"] > inject["sent"]:
        fails.append(f"rejected command statuses {c['rejected']} > injected {inject['sent']}")
    if c["received"] != c["sent"]:
        fails.append(f"commands sent {c['sent']}, received by the node (recorded) {c['received']} "
                     f"({node.get('unread_commands')} sent but never read, by the node's count of "
                     f"sequence gaps)")
    if c["answered"] != c["received"]:
        fails.append(f"commands received {c['received']}, answered {c['answered']}")
    if not churn or churn["cycles"] == 0 or churn["served"] != churn["cycles"]:
        fails.append(f"subscriber churn: {churn}")
    if node.get("panicked"):
        fails.append("the node panicked")
    if not node.get("recording_complete"):
        fails.append("the node did not report its recording complete")
    r = s["recording"]
    if r["finished"] is not True:
        fails.append(f"recording not finished (inspect: {r['finished']})")
    if r["verify_exit"] != 0:
        fails.append(f"inspect --verify exit {r['verify_exit']}")
    if r["rerun_exit"] != 0:
        fails.append(f"replay --to-node exit {r['rerun_exit']}")
    if not r["rerun_compared"] or r["rerun_identical"] != r["rerun_recorded"]:
        fails.append(f"rerun: {r['rerun_identical']} identical of {r['rerun_recorded']} recorded")
    if a.max_growth_mb is not None:
        g = mem.get("growth_after_warmup_kb")
        if g is None:
            fails.append("no memory sample after warm-up")
        elif g > a.max_growth_mb * 1024:
            fails.append(f"memory grew {g / 1024:.1f} MB after warm-up (bound {a.max_growth_mb} MB)")
        s["max_growth_mb"] = a.max_growth_mb
    s["failures"] = fails
    s["ok"] = not fails

    (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    md = markdown(s)
    (out / "summary.md").write_text(md)
    print(md)
    return 0 if not fails else 1


def mb(kb):
    return "?" if kb is None else f"{kb / 1024:.1f} MB"


def markdown(s):
    m, c, r, n = s["memory"], s["commands"], s["recording"], s["node"]
    t = s["tuner"] or {}
    lines = [
        f"# Soak: {s['minutes']:g} min at commit {s['commit']}",
        "",
        f"- verdict: {'ok' if s['ok'] else 'FAILED: ' + '; '.join(s['failures'])}",
        f"- machine load (1 min): median {m.get('load_median')}, max {m.get('load_max')}",
        f"- node RSS: {mb(m.get('first_kb'))} at start, {mb(m.get('warmup_kb'))} at warm-up "
        f"({s['warmup_min']:g} min), {mb(m.get('end_kb'))} at the end, peak {mb(m.get('peak_kb'))}; "
        f"after warm-up: slope {m.get('slope_kb_per_min')} kB/min, peak minus warm-up "
        f"{mb(m.get('growth_after_warmup_kb'))} ({m.get('samples_after_warmup')} of {m['samples']} samples)",
        heap_line(m.get("heap")),
        f"- node: RTF {n.get('rtf')}, {n.get('wingbeats')} wingbeats, statuses published "
        f"{n.get('published_statuses')}, dropped statuses {n.get('dropped_statuses')} commands "
        f"{n.get('dropped_commands')}",
        f"- commands: sent {c['sent']}, received {c['received']}, answered {c['answered']} "
        f"({c['accepted']} accepted from the tuner, {c['rejected']} rejected from the injector at "
        f"{(s['injector'] or {}).get('rate_hz')} Hz, {c['queue_full']} refused for a full control queue; "
        f"the injector skipped {(s['injector'] or {}).get('skipped')} slots it fell behind by over 0.1 s; "
        f"the node counted {n.get('unread_commands')} sent but never read)",
        f"- tuner: commands answered {t.get('commands_answered')}/{t.get('commands_sent')}, parameters "
        f"{t.get('params_answered')}/{t.get('params_sent')} ({t.get('params_refused')} refused; "
        f"{t.get('in_force_without_status')} changes seen in force but their status missed by this reader), "
        f"answer median {fmt(t.get('answer_ms_median'))} ms, "
        f"max {fmt(t.get('answer_ms_max'))} ms",
        f"- slow answers (over 1 s, `SLOW` lines of tune.log): {t.get('slow_answers')}; the node's "
        f"command path, max since start (ms): "
        f"{', '.join(f'{k} {v}' for k, v in (n.get('command_path_max_ms') or {}).items()) or '?'}",
        f"- clients: {(s['churn'] or {}).get('cycles')} subscriber cycles ({(s['churn'] or {}).get('served')} served), "
        f"{s['observers']['started']} participants came and went ({s['observers']['finished']} read to the end)",
        f"- recording: {r['bytes'] / 1e6:.1f} MB in {len(r['files'])} files, {r['messages']} messages, finished "
        f"{r['finished']}, verify exit {r['verify_exit']} (peak {r['verify_peak_mb']} MB), rerun exit "
        f"{r['rerun_exit']}: {r['rerun_identical']} of {r['rerun_recorded']} messages identical after "
        f"{r['rerun_controls']} controls ({r['rerun_s']} s, peak {r['rerun_peak_mb']} MB)",
        "",
    ]
    return "\n".join(lines)


def heap_line(h):
    if not h:
        return "- node heap (its /diagnostics memory line): not recorded"
    names = dict(resident_bytes="resident", heap_in_use_bytes="heap in use", heap_free_held_bytes="free held",
                 heap_arena_bytes="arenas")
    parts = [f"{names[k]} {mb(v['warmup_kb'])} -> {mb(v['end_kb'])} ({v['slope_kb_per_min']} kB/min)"
             for k, v in h.items()]
    return "- node heap after warm-up (its /diagnostics memory line, every second): " + ", ".join(parts)


def fmt(x):
    return "?" if x is None else f"{x:.1f}"


if __name__ == "__main__":
    sys.exit(main())
