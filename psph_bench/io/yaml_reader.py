"""Reading YAML as the configurations are read: numbers in any usual
notation (``1e-4`` is a float, as in YAML 1.2) and no key given twice.

The one YAML reader of config files, case and sweep alike (:mod:`psph_bench.config`
re-exports :func:`read_yaml`); files the suite writes itself (resolved
configs) are read back with ``yaml.safe_load``.
"""

from __future__ import annotations

import re

import yaml

__all__ = ["read_yaml"]


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-4`` as a number (YAML 1.2), not a string.

    PyYAML follows YAML 1.1, whose float pattern demands a dot (``1.0e-4``),
    so ``time.dt: 1e-4`` would arrive as the string "1e-4" and be refused as
    "must be a number": a trap for every user who writes numbers as numbers.
    """


def _no_duplicate_keys(loader, node, deep=False):
    """A mapping with a key given twice is an error: YAML keeps the last
    silently, so ``gamma: 1.4`` above ``gamma: 1.6`` ran at 1.6 unannounced."""
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # "<<" merges override by design
        key = loader.construct_object(key_node, deep=True)
        try:
            dup = key in seen
        except TypeError:
            break  # an unhashable key: SafeLoader's own error says so
        if dup:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping", node.start_mark,
                f"the key {key!r} is given twice", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_yaml_map(loader, node)


_Loader.add_constructor("tag:yaml.org,2002:map", _no_duplicate_keys)
_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
                |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def read_yaml(text: str):
    """Parse YAML text as the configs are read (numbers in any usual notation)."""
    return yaml.load(text, Loader=_Loader)
