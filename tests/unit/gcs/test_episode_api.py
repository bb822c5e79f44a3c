"""The public surfaces of trisar_gcs.control and trisar_gcs.episode stay honest."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.parametrize("package", ["trisar_gcs.control", "trisar_gcs.episode"])
def test_all_names_exist_are_sorted_and_cover_the_public_imports(package: str) -> None:
    module = importlib.import_module(package)
    names = module.__all__
    assert names == sorted(names) and len(set(names)) == len(names)
    for name in names:
        assert getattr(module, name) is not None
    public = {
        n
        for n, v in vars(module).items()
        if not n.startswith("_") and getattr(v, "__module__", "").startswith(package + ".")
    }
    assert public <= set(names), sorted(public - set(names))
