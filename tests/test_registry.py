"""The entry-point registry: discovery, lazy loading and its error messages."""

from __future__ import annotations

import importlib.metadata as metadata
import re
import sys
import textwrap
from pathlib import Path

import pytest

from harness.learner import Learner, validate_learner
from harness.registry import (
    DuplicateNameError,
    PluginLoadError,
    Registry,
    UnknownNameError,
)

GROUP = "harness.learners"


def make_distribution(root: Path, name: str, entry_points: dict[str, str]) -> None:
    """Write an installed-looking distribution (dist-info) with entry points under ``root``."""
    info = root / f"{name.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    lines = [f"[{GROUP}]"] + [f"{k} = {v}" for k, v in entry_points.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


def write_module(root: Path, name: str, source: str) -> None:
    (root / f"{name}.py").write_text(textwrap.dedent(source))


GOOD_LEARNER = """
    from harness.learner import FitResult, Learner

    class Good(Learner):
        '''A learner that is fine.'''

        def _fit(self, demos, task, *, seed):
            raise AssertionError("not called in these tests")
"""


def registry_from(root: Path) -> Registry:
    eps = [ep for dist in metadata.distributions(path=[str(root)]) for ep in dist.entry_points]
    return Registry("learner", GROUP, validate_learner, entry_points=eps)


@pytest.fixture
def plugin_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for mod in [m for m in sys.modules if m.startswith("fakeplug_")]:
        del sys.modules[mod]


def test_unknown_name_lists_known_names_and_suggests_closest(plugin_root: Path) -> None:
    make_distribution(plugin_root, "fake-a", {"rment": "fakeplug_a:Good", "bc": "fakeplug_a:Good"})
    registry = registry_from(plugin_root)
    expected = "No learner named 'rmnet'. Did you mean 'rment'? Known learners: bc, rment."
    with pytest.raises(UnknownNameError, match=re.escape(expected)):
        registry.load("rmnet")


def test_unknown_name_without_close_match_has_no_suggestion(plugin_root: Path) -> None:
    make_distribution(plugin_root, "fake-a", {"bc": "fakeplug_a:Good"})
    with pytest.raises(UnknownNameError) as info:
        registry_from(plugin_root).load("zzzzzz")
    assert "Did you mean" not in str(info.value)
    assert "Known learners: bc." in str(info.value)


def test_duplicate_name_is_listed_and_only_its_use_fails(plugin_root: Path) -> None:
    write_module(plugin_root, "fakeplug_a", GOOD_LEARNER)
    make_distribution(plugin_root, "fake-a", {"bc": "fakeplug_a:Good", "good": "fakeplug_a:Good"})
    make_distribution(plugin_root, "fake-b", {"bc": "fakeplug_b:Good"})
    registry = registry_from(plugin_root)

    assert registry.names() == ["bc", "good"]
    assert [(i.name, i.distribution) for i in registry.infos()] == [
        ("bc", "fake-a"),
        ("bc", "fake-b"),
        ("good", "fake-a"),
    ]
    assert {n: [i.distribution for i in infos] for n, infos in registry.conflicts().items()} == {
        "bc": ["fake-a", "fake-b"]
    }
    assert issubclass(registry.load("good"), Learner)
    expected = (
        "The learner name 'bc' is registered 2 times in entry-point group 'harness.learners': "
        "by distribution 'fake-a' (fakeplug_a:Good) and by distribution 'fake-b' "
        "(fakeplug_b:Good). Uninstall one of them or rename its entry point."
    )
    for use in (registry.load, registry.info):
        with pytest.raises(DuplicateNameError, match=re.escape(expected)):
            use("bc")
    loaded, failed = registry.load_all()
    assert list(loaded) == ["good"]
    assert isinstance(failed["bc"], DuplicateNameError)


def test_same_distribution_seen_twice_is_one_plugin(plugin_root: Path) -> None:
    make_distribution(plugin_root / "site", "fake-a", {"bc": "fakeplug_a:Good"})
    make_distribution(plugin_root / "build", "fake-a", {"bc": "fakeplug_a:Good"})
    eps = [
        ep
        for root in ("site", "build")
        for dist in metadata.distributions(path=[str(plugin_root / root)])
        for ep in dist.entry_points
    ]
    registry = Registry("learner", GROUP, validate_learner, entry_points=eps)
    assert registry.conflicts() == {}
    assert registry.info("bc").distribution == "fake-a"


def test_plugin_declaring_another_name_is_a_load_error(plugin_root: Path) -> None:
    write_module(plugin_root, "fakeplug_named", "class Named:\n    name = 'flip'\n")
    make_distribution(plugin_root, "fake-named", {"flip2": "fakeplug_named:Named"})
    eps = [
        ep for dist in metadata.distributions(path=[str(plugin_root)]) for ep in dist.entry_points
    ]
    registry = Registry("corruption", GROUP, declared_name=lambda obj: obj.name, entry_points=eps)
    expected = (
        "The corruption 'flip2' from distribution 'fake-named' (entry point "
        "'fakeplug_named:Named' in group 'harness.learners') failed to load: ValueError: it "
        "declares the name 'flip'; a corruption must be registered under its own name"
    )
    with pytest.raises(PluginLoadError, match=re.escape(expected)):
        registry.load("flip2")


def test_failing_plugin_is_reported_with_its_distribution_and_others_still_load(
    plugin_root: Path,
) -> None:
    write_module(plugin_root, "fakeplug_good", GOOD_LEARNER)
    write_module(plugin_root, "fakeplug_bad", "raise RuntimeError('broken on import')\n")
    make_distribution(plugin_root, "fake-good", {"good": "fakeplug_good:Good"})
    make_distribution(plugin_root, "fake-bad", {"bad": "fakeplug_bad:Bad"})
    registry = registry_from(plugin_root)

    loaded, failed = registry.load_all()

    assert list(loaded) == ["good"] and issubclass(loaded["good"], Learner)
    assert list(failed) == ["bad"]
    message = str(failed["bad"])
    assert "from distribution 'fake-bad'" in message
    assert "entry point 'fakeplug_bad:Bad'" in message
    assert "RuntimeError: broken on import" in message
    assert isinstance(failed["bad"].__cause__, RuntimeError)


def test_plugin_of_the_wrong_type_is_a_load_error(plugin_root: Path) -> None:
    write_module(plugin_root, "fakeplug_wrong", "NotALearner = 42\n")
    make_distribution(plugin_root, "fake-wrong", {"wrong": "fakeplug_wrong:NotALearner"})
    with pytest.raises(PluginLoadError, match="expected a subclass of harness.Learner, got 42"):
        registry_from(plugin_root).load("wrong")


def test_listing_imports_nothing_and_loading_is_lazy_and_cached(plugin_root: Path) -> None:
    write_module(plugin_root, "fakeplug_lazy", GOOD_LEARNER)
    make_distribution(plugin_root, "fake-lazy", {"lazy": "fakeplug_lazy:Good"})
    registry = registry_from(plugin_root)

    assert registry.names() == ["lazy"]
    info = registry.info("lazy")
    assert (info.distribution, info.version, info.value) == (
        "fake-lazy",
        "1.0",
        "fakeplug_lazy:Good",
    )
    assert "fakeplug_lazy" not in sys.modules

    first = registry.load("lazy")
    assert "fakeplug_lazy" in sys.modules
    assert registry.load("lazy") is first


def test_installed_builtins_come_from_the_host_distribution() -> None:
    from harness import plugins

    for registry in (plugins.learners, plugins.corruptions, plugins.envs):
        for info in registry.infos():
            if info.name == "rment":
                assert info.distribution == "rment-plugin"
            else:
                assert info.distribution == "robust-il-harness", info
    assert "rment" in plugins.learners
    assert plugins.learners.info("rment").value == "rment_plugin.learner:RMENT"
