"""``mprc params``: every configuration field with its default, valid range and meaning (tables row by row)."""

from __future__ import annotations

import json

from mprc.cli._common import add_config_args, check_new_file, config_from_args
from mprc.config import DEFAULT_PRESET, SCHEMA, preset, save_config


def register(sub) -> None:
    p = sub.add_parser(
        "params",
        help="list the configuration fields (name, value, range, meaning)",
        description="List every configuration field with its value in the chosen "
        f"configuration, its value in the default configuration ({DEFAULT_PRESET}), "
        "its valid range and its meaning.",
    )
    add_config_args(p)
    p.add_argument("--json", action="store_true", help="print the fields as JSON")
    p.add_argument("--save", metavar="FILE", help="write the configuration as a TOML file")
    p.add_argument("--force", action="store_true", help="with --save: replace an existing FILE")
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = config_from_args(args)
    if args.save:
        save_config(cfg, check_new_file("--save", args.save, args.force))
        print(f"wrote {args.save}")
        return 0
    default = preset(DEFAULT_PRESET)
    rows = [
        {
            "name": f.name,
            "value": cfg[f.name],
            "default": default[f.name],
            "range": f.range_text(),
            "doc": f.doc,
        }
        for f in SCHEMA
    ]
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        if isinstance(r["value"], tuple):  # a table: its doc, then one line per row
            print(f"{r['name']:<{width}}  {len(r['value'])} rows  {r['doc']}  [{r['range']}]")
            for i, row in enumerate(r["value"], start=1):
                cells = " ".join(
                    f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}"
                    for k, v in row.items()
                    if v is not None
                )  # an optional cell left out: its default
                label = f"{r['name']}[{i}]"
                print(f"{label:<{width}}  {cells}")
            continue
        print(f"{r['name']:<{width}}  {r['value']!s:<10}  {r['doc']}  [{r['range']}]")
    return 0
