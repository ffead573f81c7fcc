"""The README's Python snippets run on their own, at a tiny budget (each imports what it uses)."""

import re
from pathlib import Path

import gymnasium as gym
import pytest
from stable_baselines3.common.vec_env import VecEnv

README = Path(__file__).resolve().parents[1] / "README.md"
SNIPPETS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


@pytest.mark.parametrize("index", range(len(SNIPPETS)))
def test_snippet_runs_alone(index, tmp_path, monkeypatch):
    code = re.sub(r"\b\d{1,3}(?:_\d{3})+\b", "160", SNIPPETS[index])  # 1_000_000 steps -> one rollout
    code = code.replace(", progress_bar=True", "")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    try:
        exec(compile(code, f"README snippet {index}", "exec"), namespace)
    finally:  # every env a snippet opened is closed, whatever it did
        for value in namespace.values():
            if isinstance(value, (VecEnv, gym.Env)):
                value.close()
