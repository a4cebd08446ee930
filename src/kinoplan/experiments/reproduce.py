"""``kinoplan reproduce``: regenerate the paper's tables and figures into one folder."""

from __future__ import annotations

from pathlib import Path

from . import steering

__all__ = ["run"]


def run(out_dir: str | Path, *, quick: bool = False) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = {"steering": steering.run(out / "steering")}
    print(f"steering tables and figures -> {out / 'steering'}")
    for row in results["steering"]["translation"]:
        print(
            f"  r={row['r']}: tau*={row['arrival_time_s']:.10f} s (paper {row['paper_arrival_time_s']}), "
            f"max|u|={row['max_u']:.10f} (paper {row['paper_max_u']})"
        )
    for row in results["steering"]["rotation"]:
        print(f"  limits {row['max_rate']}: T={row['arrival_time_s']:.4f} s (paper {row['paper_arrival_time_s']})")
    return results
