"""``excavator-pin optimize``: the optimal synthesis of the drives (NSGA-II, pymoo) on Dask →
pareto.parquet, history.parquet, summary.json, pareto/ (each optimum's URDF and sidecar)."""

from __future__ import annotations

from pathlib import Path

from .._json import dumps as dumps_json
from . import add_out_arg, check_out, output_dir
from .study import add_cluster_args, check_cluster_args

OUTPUTS = ("pareto.parquet", "history.parquet", "summary.json", "pareto")


def register(sub) -> None:
    p = sub.add_parser(
        "optimize",
        help="optimal drives: NSGA-II over a study's variables",
        description="Search a study file's [variables] ranges with NSGA-II (pymoo) for the "
        "[objective] (minimize/maximize outputs) subject to the [constraints] "
        "(output = {min = x, max = y}), each generation evaluated on Dask; writes "
        "DIR/pareto.parquet, DIR/history.parquet, DIR/summary.json and DIR/pareto/ (the "
        "optimal machines as URDFs with their sidecars).",
    )
    p.add_argument("study_file", metavar="STUDY.toml", help="the study file")
    add_out_arg(p, "optimize", "pareto.parquet, history.parquet, summary.json, pareto/")
    add_cluster_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..study.optimization import optimize
    from ..study.save import default_cache
    from ..study.spec import load_study

    check_out(args.out)
    check_cluster_args(args)
    study = load_study(args.study_file)
    cache = Path(args.cache) if args.cache else default_cache(args.out)
    with output_dir(args.out, OUTPUTS) as tmp:
        opt = optimize(
            study,
            tmp,
            workers=args.workers,
            scheduler=args.scheduler,
            cache=cache,
            connect_timeout=args.connect_timeout,
        )
        opt.pareto.to_parquet(tmp / "pareto.parquet", index=False)
        opt.history.to_parquet(tmp / "history.parquet", index=False)
        (tmp / "pareto").mkdir(exist_ok=True)
        summary = {
            "study": study.name,
            "objectives": [{"output": n, "sense": s} for n, s in opt.objectives],
            "constraints": opt.constraints,
            "evaluations": opt.evaluations,
            "pareto": opt.pareto.to_dict(orient="records"),
        }
        (tmp / "summary.json").write_text(dumps_json(summary, indent=2) + "\n")
    print(f"{opt.evaluations} designs evaluated; {len(opt.pareto)} optimal:")
    for _, row in opt.pareto.iterrows():
        vals = ", ".join(f"{n} {row[n]:.6g}" for n, _ in opt.objectives)
        print(f"  {row['urdf'] or '-'}: {vals}")
    print(f"wrote {args.out}/pareto.parquet, history.parquet, summary.json, pareto/")
    return 0
