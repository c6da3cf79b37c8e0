"""Markdown tables of the launcher's `--json` reports, for the benchmark scripts.

Usage: bench_tables.py suite DIR LAYOUT... | soak FILE | recorder DIR MODE... | headline OUT
Each table carries its targets and whether they were met, so a rerun replaces the verdict with the
figures. `headline OUT` is the README's table of headline figures from the JSON that the
benchmarks of one `bench-all.sh` run left in OUT (out/).
"""
import json
import os
import sys


def load(path):
    return json.load(open(path))


def missed(p):
    return 100 * p["missed_steps"] / max(p["steps"], 1)


def missed_cell(p, digits=3):
    return f"{missed(p):.{digits}f} % ({p['missed_steps']} of {p['steps']})"


def latency_cell(p):
    return f"{p['latency_us_p50']:.0f} µs / {p['latency_us_p99']:.0f} µs"


def met(ok):
    return "met" if ok else "**not met**"


def recorded_all(rec):
    return rec["recorded"] == rec["published"]


def suite(d, layouts):
    print("| layout | lockstep RTF | lockstep RTF, recording | realtime missed steps (recording) "
          "| feedback → command p50 / p99 | recorded of published | CPU (one core) | peak RSS |")
    print("|---|---|---|---|---|---|---|---|")
    verdicts = []
    for lay in layouts:
        a, b, r = (load(f"{d}/{lay}_{k}.json") for k in ("lockstep", "lockstep_rec", "realtime"))
        p, rec = r["plant"], r["recording"]
        rss = max(a["peak_rss_bytes"], b["peak_rss_bytes"], r["peak_rss_bytes"]) / 1e6
        rtf, rtf_rec = a["plant"]["real_time_factor"], b["plant"]["real_time_factor"]
        print(f"| {lay} | {rtf:.1f}× | {rtf_rec:.1f}× | {missed_cell(p)} | {latency_cell(p)} "
              f"| {rec['recorded']} of {rec['published']} | {100 * r['cpu_share']:.0f} % | {rss:.0f} MB |")
        if lay == "composed":
            verdicts += [
                ("composed lockstep ≥ 50×", met(rtf >= 50)),
                ("composed lockstep recording ≥ 20×", met(rtf_rec >= 20)),
                ("composed realtime < 0.01 % missed", met(missed(p) < 0.01)),
                ("composed p99 < 200 µs", met(p["latency_us_p99"] < 200)),
                ("composed every message in the bag", met(recorded_all(rec))),
                ("composed < 50 % of a core", met(r["cpu_share"] < 0.5)),
                ("composed < 120 MB", met(rss < 120)),
            ]
        if lay == "split":
            verdicts += [
                ("split < 0.1 % missed", met(missed(p) < 0.1)),
                ("split p99 < 1 ms", met(p["latency_us_p99"] < 1000)),
            ]
    print()
    print("| composed, realtime | steps | missed | feedback → command p50 / p99 | CPU (one core) |")
    print("|---|---|---|---|---|")
    rows = [("feedback 1 kHz, the law at 1 kHz on it", "composed_realtime")] if "composed" in layouts else []
    rows += [(f"feedback {r} Hz, multirate law at 1 kHz", f"multirate_{r}_realtime")
             for r in os.environ.get("MULTIRATE_RATES", "").split()]
    for name, f in rows:
        r = load(f"{d}/{f}.json")
        print(f"| {name} | {r['plant']['steps']} | {missed_cell(r['plant'])} | {latency_cell(r['plant'])} "
              f"| {100 * r['cpu_share']:.1f} % |")
    r = load(f"{d}/composed_realtime_load.json")
    step, p = r["steps"][0], r["plant"]
    print()
    print("| under load (composed, realtime, two busy loops) | overshoot | static error | C final "
          "| μ final | missed steps |")
    print("|---|---|---|---|---|---|")
    print(f"| surge step −1 m/s | {100 * step['overshoot']:.2f} % | {100 * step['static_error']:.3f} % "
          f"| {step['c_final']:.2f} | {step['mu_final']:.3f} | {missed_cell(p, 2)} |")
    verdicts.append(("under load: overshoot < 5 %, C in the paper's light range [7.0, 9.5]",
                     met(step["overshoot"] < 0.05 and 7.0 <= step["c_final"] <= 9.5)))
    print()
    print("| target | verdict |")
    print("|---|---|")
    for name, v in verdicts:
        print(f"| {name} | {v} |")


def soak(path):
    r = load(path)
    p, rec, mem, step = r["plant"], r["recording"], r["memory"], r["steps"][0]
    first, last = mem["second_minute_bytes"], mem["last_minute_bytes"]
    if first is None or last is None:
        sys.exit("soak: the run is under two minutes, no memory growth to measure")
    growth = 100 * (last - first) / first
    drift = r["c_drift"][0]
    print("| measure | result | target |")
    print("|---|---|---|")
    print(f"| sim seconds, real-time factor | {p['sim_seconds']:.0f} s, {p['real_time_factor']:.4f} | — |")
    print(f"| resident memory, mean of the 2nd minute → last minute | {first / 1e6:.2f} → {last / 1e6:.2f} MB "
          f"({growth:+.1f} %) | < 5 % growth: {met(growth < 5)} |")
    print(f"| peak resident memory | {r['peak_rss_bytes'] / 1e6:.1f} MB | — |")
    print(f"| missed steps | {missed_cell(p)} | < 0.1 %: {met(missed(p) < 0.1)} |")
    print(f"| feedback → command p50 / p99 | {latency_cell(p)} | — |")
    print(f"| recorded of published | {rec['recorded']} of {rec['published']} | every message: {met(recorded_all(rec))} |")
    print(f"| C of the surge step, frozen → end | {drift['c_frozen']:.6f} → {drift['c_end']:.6f} "
          f"| no drift: {met(drift['c_frozen'] == drift['c_end'])} |")
    print(f"| surge step: overshoot, static error, μ_final | {100 * step['overshoot']:.2f} %, "
          f"{100 * step['static_error']:.3f} %, {step['mu_final']:.3f} | — |")
    print(f"| suite CPU (one core) | {100 * r['cpu_share']:.0f} % | — |")
    print(f"| plant watchdog trips | {p.get('watchdog_trips', 0)} | — |")


def recorder(d, modes):
    print("| run | real-time factor | recorded of published | topics with a loss | recorder CPU (one core) | target |")
    print("|---|---|---|---|---|---|")
    for mode in modes:
        r = load(f"{d}/recorder-{mode}.json")
        rec = r["recording"]
        cpu = rec.get("recorder_cpu_share")
        # A recorder in a container shares its process's CPU figure: none of its own to judge.
        cpu_cell = "in the container's" if cpu is None else f"{100 * cpu:.1f} %"
        target = f"no loss: {met(recorded_all(rec))}"
        if cpu is not None:
            target += f"; < 25 % of a core: {met(cpu < 0.25)}"
        print(f"| {mode} | {r['plant']['real_time_factor']:.2f} | {rec['recorded']} of {rec['published']} "
              f"| {len(rec['topics_short'])} | {cpu_cell} | {target} |")


def fleet_holds(d):
    """The largest N of the fleet run at which every suite, in both /clock set-ups, missed < 0.1 %."""
    best, n = 0, 1
    while os.path.exists(f"{d}/fleet/{n}_own_1.json"):
        runs = [load(f"{d}/fleet/{n}_{c}_{i}.json")["plant"] for c in ("own", "shared") for i in range(1, n + 1)]
        if all(missed(p) < 0.1 for p in runs):
            best = n
        n += 1
    return best, n - 1


def headline(d):
    link = "[benchmarks.md](docs/benchmarks.md#{})".format
    paper = next(r for r in load(f"{d}/core/paper.json")
                 if (r["vehicle"], r["drag"], r["thruster"]) == ("light", "quadratic", "ideal"))
    core = load(f"{d}/core/bench.json")
    lock, rec = (load(f"{d}/bench/composed_{k}.json")["plant"]["real_time_factor"] for k in ("lockstep", "lockstep_rec"))
    comp, split = (load(f"{d}/bench/{k}_realtime.json")["plant"] for k in ("composed", "split"))
    soak_r = load(f"{d}/soak/soak.json")
    mem = soak_r["memory"]
    growth = 100 * (mem["last_minute_bytes"] - mem["second_minute_bytes"]) / mem["second_minute_bytes"]
    every = "every message" if recorded_all(soak_r["recording"]) else "messages lost"
    holds, ran = fleet_holds(d)
    walls = [float(w) for w in open(f"{d}/demo/walls.txt").read().split()]
    rows = [
        ("paper light vehicle, ideal thrusters: C, μ_final, overshoot, 2 % settling",
         f"{paper['c_final']:.2f}, {paper['mu_final']:.3f}, {100 * paper['overshoot']:.2f} %, {paper['settle_time']:.3f} s",
         "design study: C ≈ 8.4, overshoot ≤ 0.5 %", "[law.md](docs/law.md#the-papers-experiment-uvss-paper)"),
        ("in-process core, 6 DOF at 1 kHz", f"{core['steps_per_second']:,.0f} steps/s", "≥ 200,000",
         link("uvss-bench-the-in-process-core")),
        ("composed, lockstep: real-time factor (recording every topic)", f"{lock:.1f}× ({rec:.1f}×)",
         "≥ 50× (≥ 20×)", link("suite")),
        ("composed, realtime 1 kHz, recording: missed steps, p99",
         f"{missed(comp):.3f} %, {comp['latency_us_p99']:.0f} µs", "< 0.01 %, < 200 µs", link("suite")),
        ("split, realtime 1 kHz: missed steps, p99",
         f"{missed(split):.3f} %, {split['latency_us_p99']:.0f} µs", "< 0.1 %, < 1 ms", link("suite")),
        ("composed suites on one domain, each < 0.1 % missed", f"{holds} (of {ran} run)", "≥ 4", link("fleet")),
        ("30-minute soak: memory growth, missed, recorded",
         f"{growth:+.1f} %, {missed(soak_r['plant']):.3f} %, {every}", "< 5 %, < 0.1 %, every message", link("soak")),
        ("`uvss demo`, whole command", f"{min(walls):.2f}–{max(walls):.2f} s", "< 1 s", link("uvss-demo")),
    ]
    print("| measure | figure | target | from |")
    print("|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


def main():
    kind, path, *rest = sys.argv[1:]
    {"suite": lambda: suite(path, rest), "soak": lambda: soak(path),
     "recorder": lambda: recorder(path, rest), "headline": lambda: headline(path)}[kind]()


if __name__ == "__main__":
    main()
