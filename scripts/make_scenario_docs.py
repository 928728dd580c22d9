"""Writes docs/scenario.md, the scenario and vehicle file reference, from the schema
(auvsim/schema/docs.py). `--check`: exit 1, writing nothing, if docs/scenario.md is out of date."""
import argparse
import sys
from pathlib import Path

from auvsim.schema.docs import scenario_markdown

DOCS = Path(__file__).resolve().parents[1] / "docs" / "scenario.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--check", action="store_true", help="only check that docs/scenario.md is up to date")
    args = parser.parse_args()
    text = scenario_markdown()
    if args.check:
        if not DOCS.exists() or DOCS.read_text() != text:
            print(f"{DOCS.name} is out of date: run python scripts/make_scenario_docs.py", file=sys.stderr)
            return 1
        return 0
    DOCS.write_text(text)
    print(f"wrote {DOCS.relative_to(DOCS.parents[1])} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
