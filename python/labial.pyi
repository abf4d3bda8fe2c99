"""Type stubs of the labial extension module (python/*.cc), for editors and type checkers."""

from os import PathLike
from typing import Any, Iterable, Literal, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
Phone = tuple[float, float, str]
FloatArray = npt.NDArray[np.float64]

class DataError(ValueError):
    """Bad data: str(e) reads "FILE: PLACE: MESSAGE"."""
    file: str
    place: str
    message: str

class UsageError(ValueError):
    """Options out of range or contradicting each other."""

def read_annotation(
    path: _Path, tier: str | None = None, lang: str | None = None, map: _Path | None = None
) -> list[Phone]: ...
def phonemize(
    text: str,
    lang: str = "fr",
    rate: int = 175,
    pauses: bool = True,
    voice: str | None = None,
    lexicon: _Path | None = None,
) -> list[Phone]: ...

class ReferenceSet:
    def __init__(self, path: _Path) -> None: ...
    @property
    def path(self) -> PathLike[str]: ...
    @property
    def metadata(self) -> dict[str, Any]: ...
    @property
    def speaker(self) -> str: ...
    @property
    def language(self) -> str: ...
    @property
    def params(self) -> list[str]: ...
    @property
    def ranges(self) -> dict[str, tuple[float, float] | None]: ...
    @property
    def keys(self) -> list[str]: ...
    @property
    def sigmoids(self) -> dict[str, dict[str, Any]]: ...
    def sigmoid(self, key: str) -> dict[str, Any]: ...
    def sigmoid_table(self) -> dict[str, Any]: ...
    @property
    def statistics(self) -> dict[str, Any]: ...
    @property
    def vowels(self) -> dict[str, dict[str, Any]]: ...
    @property
    def constraints(self) -> dict[str, Any]: ...
    @property
    def models(self) -> dict[str, dict[str, Any]]: ...
    @property
    def closure(self) -> dict[str, Any]: ...
    @property
    def lag(self) -> dict[str, float]: ...
    def __len__(self) -> int: ...

class Trajectories(TypedDict):
    time_s: FloatArray
    LA: FloatArray
    PR: FloatArray
    ST: FloatArray
    JA: FloatArray

class Synthesizer:
    def __init__(
        self,
        refset: ReferenceSet,
        *,
        rate: float = 120.0,
        speech_rate: float = 1.0,
        hyperarticulation: float = 1.0,
        adaptation: bool = True,
        method: Literal["exact", "bobyqa", "newuoa", "praxis"] = "exact",
        model: Literal["paper", "dominance", "window", "auto"] = "auto",
        lang: str | None = None,
        map: _Path | None = None,
    ) -> None: ...
    def synthesize(self, phones: Sequence[Phone]) -> Trajectories: ...
    def to_csv(self, phones: Sequence[Phone]) -> str: ...
    @property
    def options(self) -> dict[str, Any]: ...

class SmoothingSpline:
    def __call__(self, x: npt.ArrayLike, nu: int = 0) -> FloatArray: ...
    @property
    def lam(self) -> float: ...
    @property
    def degree(self) -> int: ...
    @property
    def knots(self) -> FloatArray: ...
    @property
    def summary(self) -> dict[str, Any]: ...

def smooth(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    w: npt.ArrayLike | None = None,
    lam: float | None = None,
    degree: Literal[3, 5] = 3,
) -> tuple[SmoothingSpline, float]: ...
def read_tracks(path: _Path, item: str) -> dict[str, Any]: ...
def track_items(path: _Path) -> list[str]: ...
def train(
    manifest: _Path,
    out: _Path,
    *,
    params: _Path = ...,
    map: _Path = ...,
    transitions: _Path = ...,
    all_splits: bool = False,
    threads: int = 1,
    max_rms: float = ...,
    flat: float = ...,
    edge_as_flat: bool = True,
    measure_lag: bool = True,
    loss: Literal["none", "huber", "cauchy", "soft_l1"] = ...,
    loss_scale: float = ...,
    refine: bool = True,
    st_on_pr: bool = True,
    adopt: float = ...,
    release: float = ...,
    smooth: bool = True,
    sensor_set: str = ...,
    recorded_params: bool = False,
    select: bool = True,
    folds: int = ...,
) -> dict[str, Any]: ...
def evaluate(
    refset: ReferenceSet | _Path,
    manifest: _Path,
    out: _Path,
    *,
    split: Literal["test", "train"] = "test",
    params: _Path = ...,
    recorded_params: bool = False,
    smooth: bool = True,
    sensor_set: str = ...,
    map: _Path = ...,
    baseline: bool = True,
    ablation: bool = True,
    plots: bool = True,
    baseline_frames: int = ...,
    baseline_iterations: int = ...,
    tolerance: float = ...,
    paper_weights: bool = False,
    context_vowel_targets: bool = False,
    refset_settings: bool = True,
    resistance_spread: float = ...,
    method: Literal["exact", "bobyqa", "newuoa", "praxis"] = "exact",
) -> dict[str, Any]: ...
def run(
    manifest: _Path,
    out: _Path,
    *,
    shard: str = ...,
    threads: int = 0,
    force: bool = False,
    train: bool = True,
    evaluate: bool = True,
    report: bool = True,
    baseline: bool = False,
    annotation_tolerance: float = ...,
) -> dict[str, Any]: ...
