"""Every operation of the contract is in the generated Python client.

openapi-python-client skips an operation it cannot model with a warning and
still exits 0 (without --fail-on-warning), so a client can silently lack
endpoints. This compares the operationIds of the document with the
`api/<tag>/<operation>.py` modules the generator wrote, and imports each to
see that it defines the calls a client developer uses.

Usage: client_operations.py OPENAPI_YAML CLIENT_PACKAGE_DIR
"""

import importlib
import re
import sys
from pathlib import Path

from ruamel.yaml import YAML

METHODS = ("get", "put", "post", "delete", "patch", "head", "options", "trace")
CALLS = ("sync", "sync_detailed", "asyncio", "asyncio_detailed")


def snake(name: str) -> str:
    """The generator's module name for an operationId or a tag."""
    name = re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", name)
    return re.sub(r"[^a-zA-Z0-9]+", "_", name).strip("_").lower()


def documented(document: Path) -> dict:
    """operationId -> (method path, the generator's `tag/module`)."""
    doc = YAML(typ="safe").load(document.read_text(encoding="utf-8"))
    ops = {}
    for path, item in doc["paths"].items():
        for method in METHODS:
            op = item.get(method)
            if op is None:
                continue
            op_id = op.get("operationId")
            if not op_id:
                sys.exit(f"{method.upper()} {path}: no operationId")
            tag = snake(op.get("tags", ["default"])[0])
            ops[op_id] = (f"{method.upper()} {path}", f"{tag}/{snake(op_id)}")
    return ops


def generated(package: Path) -> set:
    """`tag/module` of every generated endpoint module."""
    return {
        f"{p.parent.name}/{p.stem}"
        for p in (package / "api").glob("*/*.py")
        if p.stem != "__init__"
    }


def main() -> int:
    document, package = Path(sys.argv[1]), Path(sys.argv[2])
    ops = documented(document)
    modules = generated(package)
    missing = sorted(
        f"{op_id} ({route}; expected api/{module}.py)"
        for op_id, (route, module) in ops.items()
        if module not in modules
    )
    if missing:
        print(f"client_operations: {len(missing)} of {len(ops)} operations are missing "
              f"from the generated client:", file=sys.stderr)
        for line in missing:
            print(f"  {line}", file=sys.stderr)
        return 1
    sys.path.insert(0, str(package.parent))
    broken = []
    for op_id, (route, module) in sorted(ops.items()):
        m = importlib.import_module(f"{package.name}.api.{module.replace('/', '.')}")
        lacking = [c for c in CALLS if not callable(getattr(m, c, None))]
        if lacking:
            broken.append(f"{op_id} ({route}): api/{module}.py lacks {', '.join(lacking)}")
    if broken:
        print("client_operations: generated modules without their calls:", file=sys.stderr)
        for line in broken:
            print(f"  {line}", file=sys.stderr)
        return 1
    print(f"client_operations: all {len(ops)} operations are in the generated client")
    return 0


if __name__ == "__main__":
    sys.exit(main())
