"""`lerobot:DIR[,inference=ddim,steps=10]`: a lerobot-trained checkpoint as an actor.

DIR is a checkpoint's `pretrained_model` folder (config.json, model.safetensors and the saved
pre/post-processors), a `checkpoints/<step>` or `checkpoints/last` folder above it, or a
`lerobot-train` output_dir (its `checkpoints/last`, else its highest step).

The policy is loaded with lerobot's own machinery: `get_policy_class(<config type>).from_pretrained`
and `make_pre_post_processors(config, pretrained_path=...)`, on the CPU. Each step the flat
1144-dim observation is split into the dataset's two features, `observation.state` (76) and
`observation.environment_state` (1068), exactly as collection writes them
(`rp1m_bench.env.split_observation`), and goes preprocessor → `select_action` →
postprocessor. The policy keeps its own observation window and action queue; `reset` clears them.

Seeding: sampling policies (diffusion) draw from torch's global RNG inside lerobot's
`select_action`, so the actor keeps a private RNG state, seeded from the episode seed at `reset`,
and swaps it in around each call (`torch.random.fork_rng`): an episode is reproducible from its
seed, and the caller's global RNG is left as it was.

lerobot is imported only when such an actor is made.
"""

from __future__ import annotations

import contextlib
import json
import sys
from pathlib import Path

import numpy as np

from rp1m_bench.env import split_observation
from rp1m_bench.errors import ActorError

CONFIG = "config.json"
WEIGHTS = "model.safetensors"
PREPROCESSOR = "policy_preprocessor.json"
POSTPROCESSOR = "policy_postprocessor.json"
REQUIRED = (CONFIG, WEIGHTS, PREPROCESSOR, POSTPROCESSOR)
OPTIONS = {"inference": "inference", "steps": "inference_steps"}  # spec option -> config field

_plugins_registered = False


def _missing(folder: Path) -> list[str]:
    return [name for name in REQUIRED if not (folder / name).is_file()]


def _step_folders(checkpoints: Path) -> list[Path]:
    """Returns a `checkpoints` folder's numbered step folders, highest step first."""
    steps = [p for p in checkpoints.iterdir() if p.is_dir() and p.name.isdigit()]
    return sorted(steps, key=lambda p: int(p.name), reverse=True)


def resolve_checkpoint(path: str | Path) -> Path:
    """Returns the `pretrained_model` folder that `path` names; ActorError saying what is missing."""
    path = Path(path).expanduser()
    if not path.is_dir():
        raise ActorError(f"lerobot actor: {path} is not a folder (expected a lerobot checkpoint's "
                         "pretrained_model folder, a checkpoints/<step> folder or a lerobot-train output_dir)")
    candidates = [path, path / "pretrained_model"]
    checkpoints = path / "checkpoints"
    if checkpoints.is_dir():
        candidates.append(checkpoints / "last" / "pretrained_model")
        candidates += [step / "pretrained_model" for step in _step_folders(checkpoints)]
    for folder in candidates:
        if folder.is_dir() and not _missing(folder):
            return folder
    # not a checkpoint: name what is missing where it looks most like one
    partial = [f for f in candidates if f.is_dir() and len(_missing(f)) < len(REQUIRED)]
    hint = ""
    if (path / "policy.json").exists() or (path / "checkpoint" / "policy.json").exists():
        hint = "; it looks like an `rp1m-bench train` run: use --actor policy:DIR"
    if partial:
        folder = partial[0]
        raise ActorError(f"lerobot actor: {folder} is not a complete lerobot checkpoint: it lacks "
                         f"{', '.join(_missing(folder))}{hint}")
    raise ActorError(
        f"lerobot actor: {path} is not a lerobot checkpoint: found no {', '.join(REQUIRED)} in it, in "
        f"pretrained_model/ or in checkpoints/<step>/pretrained_model/{hint}"
    )


def _register_plugins() -> None:
    """Imports the installed `lerobot_policy_*` plugins (once), so that their types are known."""
    global _plugins_registered
    if not _plugins_registered:
        from lerobot.utils.import_utils import register_third_party_plugins

        register_third_party_plugins()
        _plugins_registered = True


def _uses_step(processor_file: Path, registry_name: str) -> bool:
    try:
        steps = json.loads(processor_file.read_text()).get("steps", [])
    except (OSError, ValueError):
        return False
    return any(step.get("registry_name") == registry_name for step in steps)


def check_processor_steps(folder: Path) -> None:
    """Raises ActorError unless every step of the folder's saved pre/post-processors is one of the
    steps registered with lerobot's `ProcessorStepRegistry` (lerobot's own, and installed plugins').

    lerobot would otherwise import and instantiate a step named by its module path (`"class":
    "module.Name"`, called with the JSON's config): data that runs code. Checked before lerobot
    reads the files."""
    from lerobot.processor.pipeline import ProcessorStepRegistry

    known = set(ProcessorStepRegistry.list())
    for name in (PREPROCESSOR, POSTPROCESSOR):
        path = folder / name
        try:
            steps = json.loads(path.read_text()).get("steps", [])
        except (OSError, ValueError, AttributeError) as exc:
            raise ActorError(f"lerobot actor: {path} is not a processor config ({exc})") from None
        if not isinstance(steps, list):
            raise ActorError(f"lerobot actor: {path}: 'steps' is not a list")
        for i, step in enumerate(steps):
            registry_name = step.get("registry_name") if isinstance(step, dict) else None
            if registry_name not in known:
                named = step.get("class", registry_name) if isinstance(step, dict) else step
                raise ActorError(
                    f"lerobot actor: {path}: step {i} is {named!r}, not a registered lerobot processor step; "
                    "steps named by a module path would be imported and run, so they are refused "
                    f"(registered: {', '.join(sorted(known))})")


class LerobotActor:
    """Acts with a lerobot policy checkpoint (see the module docstring)."""

    def __init__(self, path: str | Path, options: dict[str, str] | None = None) -> None:
        folder = resolve_checkpoint(path)
        options = dict(options or {})
        try:
            saved_type = json.loads((folder / CONFIG).read_text())["type"]
        except (OSError, ValueError, KeyError, TypeError):
            raise ActorError(f"lerobot actor: {folder / CONFIG} is not a lerobot policy config (no 'type')") from None

        import torch
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors
        from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

        _register_plugins()
        known = PreTrainedConfig.get_known_choices()
        if saved_type not in known:
            raise ActorError(
                f"lerobot actor: {folder} holds a {saved_type!r} policy, which lerobot does not know "
                "(for rp1m_* types: pip install --no-deps -e plugins/lerobot_policy_rp1m)"
            )
        check_processor_steps(folder)
        # lerobot prints "Loading weights from local directory": keep stdout for reports (--json)
        with contextlib.redirect_stdout(sys.stderr):
            config = PreTrainedConfig.from_pretrained(folder, cli_overrides=["--device=cpu"])
            config.device = "cpu"
            self._apply_options(config, options, folder)
            config.pretrained_path = folder
            policy = get_policy_class(config.type).from_pretrained(folder, config=config)
            overrides = {}
            if _uses_step(folder / PREPROCESSOR, "device_processor"):
                overrides["preprocessor_overrides"] = {"device_processor": {"device": "cpu"}}
            preprocessor, postprocessor = make_pre_post_processors(config, pretrained_path=str(folder),
                                                                   **overrides)
        inputs = set(config.input_features or {})
        if not inputs or not inputs <= {OBS_STATE, OBS_ENV_STATE}:
            raise ActorError(f"lerobot actor: {folder}: the policy reads {sorted(inputs)}; the piano "
                             f"environment gives only {OBS_STATE} and {OBS_ENV_STATE}")
        action = (config.output_features or {}).get(ACTION)
        if action is None or tuple(action.shape) != (39,):
            raise ActorError(f"lerobot actor: {folder}: the policy's action is "
                             f"{None if action is None else tuple(action.shape)}, the piano's is (39,)")
        self.folder = folder
        self.name = f"lerobot:{path}"
        self.policy = policy.eval()
        self.config = config
        self.preprocessor, self.postprocessor = preprocessor, postprocessor
        self._inputs = inputs
        self._keys = (OBS_STATE, OBS_ENV_STATE)
        self._torch = torch
        self._rng_state = torch.Generator().manual_seed(0).get_state()

    @staticmethod
    def _apply_options(config, options: dict[str, str], folder: Path) -> None:
        unknown = set(options) - set(OPTIONS)
        if unknown:
            raise ActorError(f"lerobot actor options are {', '.join(f'{k}=' for k in OPTIONS)}; "
                             f"got {sorted(unknown)}")
        for option, value in options.items():
            attribute = OPTIONS[option]
            if not hasattr(config, attribute):
                raise ActorError(f"lerobot actor: {folder}: a {config.type} policy has no {attribute!r} "
                                 f"(the {option}= option is for diffusion policies)")
            setattr(config, attribute, int(value) if option == "steps" else value)
        if options and hasattr(config, "project_config"):
            try:
                config.project_config()  # the project's own checks of the inference mode
            except (ValueError, TypeError) as exc:
                raise ActorError(f"lerobot actor: {folder}: {exc}") from None

    def reset(self, env, seed: int) -> None:
        self.policy.reset()
        self._rng_state = self._torch.Generator().manual_seed(int(seed)).get_state()

    def batch(self, observation: np.ndarray) -> dict:
        """Returns the observation as the dataset's two features (unbatched float32 tensors)."""
        state, env_state = split_observation(np.asarray(observation, dtype=np.float32))
        tensors = dict(zip(self._keys, (state, env_state), strict=True))
        return {k: self._torch.from_numpy(np.ascontiguousarray(v)) for k, v in tensors.items() if k in self._inputs}

    def act(self, observation: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.random.fork_rng(devices=[]), torch.inference_mode():
            torch.set_rng_state(self._rng_state)
            action = self.postprocessor(self.policy.select_action(self.preprocessor(self.batch(observation))))
            self._rng_state = torch.get_rng_state()
        return action.reshape(-1).to(torch.float64).numpy()


def make_lerobot_actor(arg: str) -> LerobotActor:
    """Parses `DIR[,inference=ddim,steps=10]`."""
    if not arg:
        raise ActorError("lerobot actors need a checkpoint: --actor lerobot:outputs/train/run/checkpoints/last/pretrained_model")
    path, *items = arg.split(",")
    bad = [item for item in items if "=" not in item]
    if bad:
        raise ActorError(f"lerobot actor options are name=value; got {bad}")
    options = dict(item.split("=", 1) for item in items)
    return LerobotActor(path, options)
