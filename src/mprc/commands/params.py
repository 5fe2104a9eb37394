"""``mprc params``: every configuration field with its default, valid range and meaning."""

from __future__ import annotations

import json

from mprc.commands._common import add_config_args, config_from_args
from mprc.config import SCHEMA, save_config


def register(sub) -> None:
    p = sub.add_parser("params", help="list the configuration fields (name, value, range, meaning)",
                       description="List every configuration field with its value in the chosen "
                                   "configuration, its valid range and its meaning.")
    add_config_args(p)
    p.add_argument("--json", action="store_true", help="print the fields as JSON")
    p.add_argument("--save", metavar="FILE", help="write the configuration as a TOML file")
    p.set_defaults(func=run)


def run(args) -> int:
    cfg = config_from_args(args)
    if args.save:
        save_config(cfg, args.save)
        print(f"wrote {args.save}")
        return 0
    rows = [{"name": f.name, "value": cfg[f.name], "default": f.default, "range": f.range_text(),
             "doc": f.doc} for f in SCHEMA]
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        print(f"{r['name']:<{width}}  {r['value']!s:<10}  {r['doc']}  [{r['range']}]")
    return 0
