"""Check that a client generated from the OpenAPI document has every operation of it.

    python check.py openapi/openapi.json GENERATED_PACKAGE_DIR BASE_URL

``openapi-python-client generate`` writes one module per operation under ``api/<tag>/``,
each with its method and URL template in ``_get_kwargs``. Every (method, path) of the
document must be among them, each module must import, and the generated ``fk`` must answer a
real server with its typed model: the document is one generators read whole.
"""

from __future__ import annotations

import importlib
import json
import pathlib
import re
import sys

METHODS = {"get", "put", "post", "delete", "patch", "head", "options"}


def main(document: str, package_dir: str, base_url: str) -> None:
    spec = json.loads(pathlib.Path(document).read_text())
    wanted = {
        (method, path)
        for path, item in spec["paths"].items()
        for method in item
        if method in METHODS
    }
    package = pathlib.Path(package_dir).resolve()
    sys.path.insert(0, str(package.parent))
    found: dict[tuple[str, str], str] = {}
    for module_file in sorted((package / "api").rglob("*.py")):
        if module_file.name == "__init__.py":
            continue
        text = module_file.read_text()
        method = re.search(r'"method": "(\w+)"', text)
        url = re.search(r'"url": "([^"]+)"', text)
        if method and url:
            name = ".".join(module_file.relative_to(package.parent).with_suffix("").parts)
            importlib.import_module(name)
            found[(method.group(1), url.group(1))] = name
    missing = sorted(wanted - set(found))
    if missing:
        raise SystemExit(f"the generated client lacks {len(missing)} operations: {missing}")
    print(f"the generated client has all {len(wanted)} operations of the document")

    # One call through the generated code: its request model in, its response model out.
    root = package.name
    client_module = importlib.import_module(f"{root}.client")
    fk = importlib.import_module(found[("post", "/v1/fk")])
    models = importlib.import_module(f"{root}.models")
    client = client_module.Client(base_url=base_url)
    answer = fk.sync(client=client, body=models.FkRequest.from_dict({"joints": [0.3, 0.5, 0, 1.2, 0, 0.8, 0]}))
    if type(answer).__name__ != "FkResponse":
        raise SystemExit(f"the generated fk answered {answer!r}, not an FkResponse")
    print(f"the generated fk answers an FkResponse (TCP at {answer.pose.position})")


if __name__ == "__main__":
    main(*sys.argv[1:4])
