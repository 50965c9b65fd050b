"""Wall times of whole processes, the binaries interleaved: each of RUNS
rounds runs every binary once with ARGS (split at spaces). Prints, for each
binary, `LABEL BINARY min .. ms p10 .. ms median .. ms`. The host's speed
drifts, so alternating is what makes two binaries comparable; the least is
the figure least disturbed by other load.
Usage: python3 benches/interleave.py LABEL RUNS "ARGS" BINARY..."""
import subprocess
import sys
import time


def main():
    label, runs, args, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4:]
    times = {b: [] for b in bins}
    for _ in range(runs):
        for b in bins:
            t0 = time.perf_counter()
            subprocess.run([b] + args, check=True, stdout=subprocess.DEVNULL)
            times[b].append(time.perf_counter() - t0)
    for b in bins:
        v = sorted(times[b])
        print(f"{label} {b} min {v[0] * 1e3:.3f} ms p10 {v[len(v) // 10] * 1e3:.3f} ms "
              f"median {v[len(v) // 2] * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
