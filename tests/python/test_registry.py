"""The package imports from the build tree and reaches the registry as the CLI does."""

import json

import pytest

import prefmarl


def test_import_finds_the_build_trees_plugins(cli):
    listed = json.loads(cli("plugins", "--json"))
    assert prefmarl.plugin_folders() == listed["folders"]
    from_python = {(c["interface"], c["name"], c["library"]) for c in prefmarl.plugins()}
    from_cli = {(c["interface"], c["name"], c["library"]) for c in listed["components"]}
    assert from_python == from_cli
    assert ("environment", "usv_pursuit") in {(c["interface"], c["name"]) for c in prefmarl.plugins()}


def test_describe_gives_the_clis_parameters(cli):
    described = prefmarl.describe("environment", "usv_pursuit")
    from_cli = json.loads(cli("describe", "environment", "usv_pursuit", "--json"))
    assert [p["name"] for p in described["parameters"]] == [p["name"] for p in from_cli["parameters"]]
    for ours, theirs in zip(described["parameters"], from_cli["parameters"]):
        assert ours["default"] == theirs["default"], ours["name"]
        assert ours["type"] == theirs["type"]
    assert described["summary"] == from_cli["summary"]


def test_resolve_params_fills_defaults_and_keeps_given_values():
    resolved = prefmarl.resolve_params("environment", "usv_pursuit", {"max_steps": 50, "attack_range": 120.5})
    assert resolved["max_steps"] == 50
    assert resolved["attack_range"] == 120.5
    defaults = {p["name"]: p["default"] for p in prefmarl.describe("environment", "usv_pursuit")["parameters"]}
    assert resolved["num_pursuers"] == defaults["num_pursuers"]


def test_error_hierarchy():
    assert issubclass(prefmarl.ConfigError, prefmarl.Error) and issubclass(prefmarl.ConfigError, ValueError)
    assert issubclass(prefmarl.PluginError, prefmarl.Error) and issubclass(prefmarl.PluginError, LookupError)
    assert issubclass(prefmarl.FileError, prefmarl.Error) and issubclass(prefmarl.FileError, OSError)
    assert issubclass(prefmarl.MissingFileError, prefmarl.FileError)
    assert issubclass(prefmarl.MissingFileError, FileNotFoundError)


def test_unknown_component_names_the_available_ones():
    with pytest.raises(prefmarl.PluginError, match="unknown environment 'usv_persuit'.*usv_pursuit"):
        prefmarl.make_env("usv_persuit")
    with pytest.raises(prefmarl.PluginError, match="unknown evaluator 'nope'"):
        prefmarl.make_evaluator("nope")


def test_unknown_or_bad_parameter_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="unknown parameter 'max_step'.*max_steps") as raised:
        prefmarl.make_env("usv_pursuit", params={"max_step": 10})
    # A dict has no lines: the message names none.
    assert "(line" not in str(raised.value)
    with pytest.raises(prefmarl.ConfigError, match="'max_steps' expects int, got abc"):
        prefmarl.make_env("usv_pursuit", params={"max_steps": "abc"})
    with pytest.raises(prefmarl.ConfigError, match="parameters must be a dict"):
        prefmarl.make_env("usv_pursuit", params=[1, 2])
    with pytest.raises(prefmarl.ConfigError, match="num_envs"):
        prefmarl.make_env("usv_pursuit", num_envs=0)


def test_missing_file_is_a_file_not_found_error(tmp_path):
    missing = tmp_path / "none.h5"
    with pytest.raises(FileNotFoundError, match="none.h5"):
        prefmarl.read_episodes(str(missing))
    with pytest.raises(FileNotFoundError, match="none.jsonl"):
        prefmarl.read_labels(str(tmp_path / "none.jsonl"))
    with pytest.raises(prefmarl.FileError, match="not_h5"):
        bad = tmp_path / "not_h5.h5"
        bad.write_text("not an HDF5 file")
        prefmarl.read_episodes(str(bad))
