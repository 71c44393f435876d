"""Writing the files of one run: time series, summary JSON and figures."""
from __future__ import annotations

import json
from pathlib import Path


def run_meta(cfg, model) -> dict:
    return {
        "strategy": cfg.strategy, "goal": list(cfg.goal), "stiffness": cfg.stiffness, "force_des": cfg.force_des,
        "joint_names": list(model.joint_names), "joint_lower": model.lower.tolist(),
        "joint_upper": model.upper.tolist(),
        "threshold_m": cfg.threshold if cfg.threshold is not None else model.arm_length,
    }


def write_run(res, out_dir: Path, plots: bool = True) -> list[Path]:
    from uvms.model import load_model

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    p = out_dir / "summary.json"
    p.write_text(json.dumps(res.summary, indent=2, default=float))
    files.append(p)
    p = out_dir / "config.json"
    p.write_text(res.config.model_dump_json(indent=2))
    files.append(p)
    if res.result is not None:
        df = res.result.to_pandas()
        p = out_dir / "timeseries.csv"
        df.to_csv(p, index=False)
        files.append(p)
        if plots:
            from uvms.viz.plots import save_run_figures

            files += save_run_figures(df, run_meta(res.config, load_model(res.config.model)), out_dir)
    return files
