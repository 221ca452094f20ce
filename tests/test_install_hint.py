"""The install hint for an optional extra names what to install, for a wheel and a checkout."""

from __future__ import annotations

from importlib import metadata

from dubtour.errors import install_hint


def test_hint_lists_the_extras_requirements(monkeypatch):
    reqs = ['numpy>=1.24', 'pyarrow>=14; extra == "batch"', 'tqdm>=4.60; extra == "batch"',
            'pytest>=7; extra == "test"']
    monkeypatch.setattr(metadata, "requires", lambda name: reqs)
    hint = install_hint("batch")
    assert hint.startswith("pip install 'pyarrow>=14' 'tqdm>=4.60' (or pip install '.[batch]'")
    assert "pytest" not in hint and "dubtour[" not in hint


def test_hint_without_metadata_is_the_checkout_form(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(metadata, "requires", missing)
    assert install_hint("batch") == "pip install '.[batch]' in a dubtour checkout"
