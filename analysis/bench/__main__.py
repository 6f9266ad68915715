"""``python -m analysis.bench [--quick] [--part ...] [--merge ...]``: the benchmarks
(``analysis.bench.cases``)."""

from analysis.bench.cases import main

raise SystemExit(main())
