"""The ``run_scenario`` executable: claims ``--out`` before anything heavy is imported, then runs the scenario.

Importing the runner (rclpy, the plant model, scipy, pydantic) takes 1-4 s; the run directory is claimed before
that (:func:`gfvsi_common.outdir.claim_output_dir`), so a second run on a directory in use is refused at once,
naming the first. Everything else is :func:`gfvsi_bringup.runner.main`.
"""

from __future__ import annotations

import argparse
import sys

from gfvsi_common.outdir import OutputDirError, claim_output_dir

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run ``run_scenario``; return the exit status (see :func:`gfvsi_bringup.runner.main`)."""
    args = sys.argv[1:] if argv is None else list(argv)
    early = argparse.ArgumentParser(add_help=False)
    early.add_argument("--out")
    early.add_argument("--force", action="store_true")
    known, _ = early.parse_known_args(args)
    claim = None
    if known.out and not {"-h", "--help"} & set(args):
        try:
            claim = claim_output_dir(known.out, "run_scenario", force=known.force,
                                     reuse=lambda existing: "bag" in existing)  # the runner refuses a bag itself
        except OutputDirError as error:
            print(f"run_scenario: {error}", file=sys.stderr)
            return 2
    from .runner import main as run

    try:
        return run(args, claim=claim)
    finally:
        if claim is not None:
            claim.release()


if __name__ == "__main__":
    sys.exit(main())
