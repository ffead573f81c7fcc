"""The paper's agent reads its features from the curiosity module: phi(s_t) = f(s_t, no action) (eq. 4) feeds
the LSTM (section V.A), and eq. 8 trains the forward model with the policy gradient and the module's losses.

:class:`AR4EFeaturesExtractor` computes phi with a :class:`~sb3_ar4e.StateTransitionNetwork` of its own,
built from plain-data kwargs so SB3 can save and load the model. :func:`share_forward_model` then makes the
:class:`~sb3_ar4e.AR4EModule` use that very network, so both optimizers step the same tensors::

    env = AR4ERewardWrapper(venv)
    model = RecurrentA2C("CnnLstmPolicy", env, policy_kwargs=ar4e_policy_kwargs(env.module))
    share_forward_model(model, env.module)
    model.learn(100_000, callback=AR4ECallback())

A loaded model holds a fresh copy of the network: call :func:`share_forward_model` again after
``RecurrentA2C.load`` (and ``module.restore``).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import Any, Literal, TypeVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch.nn import functional as F
from torch.utils.hooks import RemovableHandle

from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.curiosity import AR4EModule, CuriosityModule
from sb3_ar4e.curiosity.spaces import ImageLayout
from sb3_ar4e.networks import StateTransitionNetwork

SelfAlgorithm = TypeVar("SelfAlgorithm", bound=BaseAlgorithm)


class AR4EFeaturesExtractor(BaseFeaturesExtractor):
    """phi(s) = f(s, no action) (eq. 4) as an SB3 features extractor, L2-normalised with
    ``normalize_features`` exactly as :meth:`AR4EModule.encode` computes it.

    SB3 scales uint8 images to [0, 1] and makes them channel-first before the extractor; float channel-last
    frames, which SB3 leaves as they are, are transposed here.

    :param observation_space: the policy's observation space, a 3-D image ``Box`` of at least 16x16
    :param n_codes: the ARM's action codes, "no action" included (``module.forward_model.arm.n_codes``)
    :param noop_code: the code of "no action" (``module.noop_code``)
    :param feature_dim: size of phi (``module.feature_dim``)
    :param normalize_features: L2-normalise phi (``module.normalize_features``)
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        n_codes: int,
        noop_code: int,
        feature_dim: int = 256,
        normalize_features: bool = False,
    ) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 3:
            # SB3 scales only 3-D uint8 Boxes to [0, 1]; a 2-D frame would reach the network unscaled.
            raise ValueError(
                f"AR4EFeaturesExtractor needs a 3-D image Box (C, H, W) or (H, W, C); got {observation_space!r}"
            )
        if not 0 <= noop_code < n_codes:
            raise ValueError(f"noop_code must be one of the {n_codes} action codes, got {noop_code}")
        if feature_dim < 1:
            raise ValueError(f"feature_dim must be at least 1, got {feature_dim}")
        layout = ImageLayout.from_space(observation_space)
        super().__init__(observation_space, features_dim=feature_dim)
        self.layout = layout
        self.n_codes, self.noop_code = n_codes, noop_code
        # the module's "reward" mode normalises only its reward; the policy then reads phi as it is
        self.normalize_features = normalize_features is True
        self.forward_model = StateTransitionNetwork(layout.channels, layout.height, layout.width, n_codes, feature_dim)
        # Hooks that tell the sharing module its weights changed, kept to remove them when sharing again.
        self._sharing_hooks: list[RemovableHandle] = []

    @property
    def image_shape(self) -> tuple[int, int, int]:
        """(channels, height, width) of the network input."""
        return self.layout.channels, self.layout.height, self.layout.width

    def forward(self, observations: th.Tensor) -> th.Tensor:
        images = observations if self.layout.channels_first else observations.permute(0, 3, 1, 2)
        network = self.forward_model
        # The same operations as AR4EModule.encode, so both give the same phi bit for bit.
        no_action = network.action_projections()[self.noop_code]
        phi = network.predict_projected(network.encode_state(images), no_action)
        return F.normalize(phi, dim=1) if self.normalize_features else phi


def ar4e_policy_kwargs(module: CuriosityModule) -> dict[str, Any]:
    """``policy_kwargs`` of a policy whose features are ``module``'s phi; merge your own entries into it.

    :param module: the :class:`~sb3_ar4e.AR4EModule` the policy will share its forward model with
    :return: ``features_extractor_class`` and ``features_extractor_kwargs`` (plain data, safe to pickle)
    """
    module = _check_module(module)
    return {
        "features_extractor_class": AR4EFeaturesExtractor,
        "features_extractor_kwargs": {
            "n_codes": module.forward_model.arm.n_codes,
            "noop_code": module.noop_code,
            "feature_dim": module.feature_dim,
            "normalize_features": module.normalize_features is True,
        },
    }


def share_forward_model(
    model: SelfAlgorithm,
    module: CuriosityModule | None = None,
    weights_from: Literal["module", "policy"] = "module",
) -> SelfAlgorithm:
    """Make ``module`` use the policy's forward model (the same Parameter objects), so the policy gradient
    and the module's losses train the same weights, each with its own optimizer.

    Call it once both exist: after building a model, and again after ``load`` (a loaded model has its own
    copy). ``weights_from="module"`` (default) copies the module's weights into the policy's network first: on a
    new run the module's initialisation wins over the policy's orthogonal one; on a resume, model and module
    were saved holding the same tensors, so either side gives the saved weights. The module's Adam is rebuilt
    over the shared parameters with its state kept; the policy's optimizer already holds them. Every step of
    the policy's optimizer and every load of the policy's weights then expires the module's cached encodings.

    :param model: an SB3 model built with ``policy_kwargs=ar4e_policy_kwargs(module)`` (one shared extractor)
    :param module: the :class:`~sb3_ar4e.AR4EModule`; None takes the one of the ``AR4ERewardWrapper`` in the
        model's env
    :param weights_from: which side's current weights the shared network keeps: "module" or "policy"
    :return: ``model``
    """
    if module is None:
        module = find_reward_wrapper(model.get_env()).module
    module = _check_module(module)
    if weights_from not in ("module", "policy"):
        raise ValueError(f"weights_from must be 'module' or 'policy', got {weights_from!r}")
    extractor = _shared_extractor(model)
    _check_compatible(model, extractor, module)
    network = extractor.forward_model
    if module.forward_model is not network:
        if weights_from == "module":
            network.load_state_dict(module.forward_model.state_dict())
        module.replace_forward_model(network)
    for handle in extractor._sharing_hooks:
        handle.remove()
    bump = _version_bumper(module)
    extractor._sharing_hooks = [
        model.policy.optimizer.register_step_post_hook(bump),
        network.register_load_state_dict_post_hook(bump),
    ]
    module.bump_weights_version()
    return model


def _check_module(module: CuriosityModule) -> AR4EModule:
    if not isinstance(module, AR4EModule):
        raise TypeError(
            f"Shared features need an AR4EModule (phi = f(s, no action) of its forward model); got "
            f"{type(module).__name__}"
        )
    return module


def _shared_extractor(model: BaseAlgorithm) -> AR4EFeaturesExtractor:
    policy = model.policy
    extractor = getattr(policy, "features_extractor", None)
    if not isinstance(extractor, AR4EFeaturesExtractor):
        raise TypeError(
            f"The policy's features extractor is a {type(extractor).__name__}, not an AR4EFeaturesExtractor: build "
            "the model with policy_kwargs=ar4e_policy_kwargs(module)"
        )
    for name in ("pi_features_extractor", "vf_features_extractor"):
        if getattr(policy, name, extractor) is not extractor:
            raise ValueError("The actor and critic have separate extractors: use share_features_extractor=True")
    return extractor


def _check_compatible(model: BaseAlgorithm, extractor: AR4EFeaturesExtractor, module: AR4EModule) -> None:
    layout = module.layout
    ours = (extractor.image_shape, extractor.n_codes, extractor.noop_code, extractor.features_dim)
    ours += (extractor.normalize_features,)
    theirs = ((layout.channels, layout.height, layout.width), module.forward_model.arm.n_codes, module.noop_code)
    theirs += (module.feature_dim, module.normalize_features is True)
    if ours != theirs:
        names = "(image shape, n_codes, noop_code, feature_dim, normalize_features)"
        raise ValueError(
            f"The policy's AR4EFeaturesExtractor {names} = {ours} does not match the module's {theirs}: build the "
            "model with policy_kwargs=ar4e_policy_kwargs(module)"
        )
    policy = model.policy
    scaled = policy.normalize_images and is_image_space(policy.observation_space)
    if scaled != (layout.scale != 1.0):
        raise ValueError(
            f"The module scales frames by {layout.scale:g} but the policy {'does' if scaled else 'does not'} divide "
            "them by 255 (normalize_images): the two would compute phi on different inputs"
        )
    devices = {p.device for p in extractor.parameters()} | {p.device for p in module.parameters()}
    if len(devices) > 1:
        raise ValueError(f"The model and the module must be on the same device; their weights are on {devices}")


def _version_bumper(module: AR4EModule) -> Callable[..., None]:
    # A weak reference: the policy's hooks must not keep a discarded module alive.
    ref = weakref.ref(module)

    def bump(*_: Any) -> None:
        target = ref()
        if target is not None:
            target.bump_weights_version()

    return bump
