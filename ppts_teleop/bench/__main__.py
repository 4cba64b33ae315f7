"""``make bench``: every benchmark module's figures, printed (speed targets live here)."""
import importlib
import json
import sys
import time

# Each module has run() -> dict of figures.
MODULES = ['controller', 'replay', 'relay', 'remote', 'bags', 'stack']


def main(argv=None):
    """Run the benchmarks named on the command line (default: all) and print their figures."""
    names = (sys.argv[1:] if argv is None else argv) or MODULES
    results = {}
    for name in names:
        module = importlib.import_module(f'ppts_teleop.bench.{name}')
        started = time.monotonic()
        print(f'== {name}', flush=True)
        figures = module.run()
        figures['bench_wall_s'] = round(time.monotonic() - started, 1)
        for key, value in figures.items():
            if isinstance(value, dict) and '/' in key:  # one configuration (layout/executor)
                print(f'  -- {key}')
                for label, figure in value.items():
                    print(f'     {label}: {figure}')
            else:
                print(f'  {key}: {value}')
        results[name] = figures
    print(json.dumps(results, indent=1, default=str))
    return 0


if __name__ == '__main__':
    sys.exit(main())
