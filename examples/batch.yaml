# A small batch for `uavplan bench examples/batch.yaml -o rows.jsonl` (docs/bench.md).
scenarios: [paper-set1-mixed, paper-set2-mobile]   # files or globs relative to this file, or
                                                   # names of bundled scenarios
planners:
  - {name: aco-apf, params: {iterations: 100}}
  - {name: aco, params: {iterations: 100, elitist: 0}}
  - {name: aco, params: {iterations: 100, elitist: 1}}
  - {name: astar}
seeds: 3             # 0, 1, 2; or a list such as [3, 17, 42]
time_limit: 60       # optional, seconds per task
