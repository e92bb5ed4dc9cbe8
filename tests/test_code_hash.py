"""Stage configs carry a hash of the code they run: docstrings/comments don't count, code does."""

from pathlib import Path

from motioncomp.study import cache, codehash, plan


def _hash_of(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return codehash._file_hash(path)


def test_docstrings_and_comments_do_not_change_the_hash(tmp_path):
    a = _hash_of(tmp_path, "a.py", 'def f(x):\n    return x + 1\n')
    b = _hash_of(tmp_path, "b.py", '"""Module."""\n\ndef f(x):\n    """Adds one."""\n    # a comment\n    return x + 1\n')
    assert a == b


def test_a_code_change_changes_the_hash(tmp_path):
    a = _hash_of(tmp_path, "a.py", "import torch.nn as nn\nact = nn.GELU(approximate='tanh')\n")
    b = _hash_of(tmp_path, "b.py", "import torch.nn as nn\nact = nn.GELU()\n")
    assert a != b


def test_stage_kinds_cover_real_code_and_differ():
    hashes = {kind: plan.stage_code(kind) for kind in plan.CODE}
    assert all(len(h) == 16 for h in hashes.values())
    assert len(set(hashes.values())) == len(hashes)
    # a package hashes every file below it, so it differs from its first module alone
    assert cache.code_hash("motioncomp.sampling") != cache.code_hash("motioncomp.sampling.samplers")


def test_stage_configs_include_their_code(tmp_path):
    from motioncomp.study.cache import Pipeline
    from motioncomp.study.plan import Study
    from motioncomp.study.presets import get_preset

    study = Study(Pipeline(tmp_path, progress=False), get_preset("smoke"))
    key = study.samples("x", ["reach+x"], [1.0], "blend", "ddpm")
    stages = study.pipeline.stages
    assert stages[key].config["code"] == plan.stage_code("sample")
    assert stages["policies/reach+x"].config["code"] == plan.stage_code("train")
    assert stages["data/reach+x"].config["code"] == plan.stage_code("data")
