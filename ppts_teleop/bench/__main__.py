"""``make bench``: every benchmark module's figures, printed (speed targets live here)."""
import argparse
import importlib
import json
import sys
import time

# Each module has run() -> dict of figures; ``pubsub`` is run only when named.
MODULES = ['controller', 'replay', 'relay', 'remote', 'bags', 'stack']
OPTIONAL = ['pubsub']


def main(argv=None):
    """Run the benchmarks named on the command line (default: all) and print their figures."""
    parser = argparse.ArgumentParser(
        prog='python -m ppts_teleop.bench',
        description='Run benchmarks and print their figures (docs/performance.md).')
    parser.add_argument('names', nargs='*', metavar='NAME',
                        help=f'benchmarks to run (default: all of {" ".join(MODULES)}; '
                        f'also: {" ".join(OPTIONAL)})')
    names = parser.parse_args(sys.argv[1:] if argv is None else argv).names or MODULES
    unknown = [name for name in names if name not in MODULES + OPTIONAL]
    if unknown:
        parser.error(f'unknown benchmark {", ".join(unknown)} (choose from '
                     f'{", ".join(MODULES + OPTIONAL)})')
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
