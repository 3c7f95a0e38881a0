import os
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception): ...
class InputError(Error): ...
class RunError(Error): ...

def presets() -> list[tuple[str, str]]: ...

class Scenario:
    @staticmethod
    def preset(name: str, **overrides: Any) -> Scenario: ...
    @staticmethod
    def from_toml(text_or_path: str) -> Scenario: ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    def set(self, field: str, value: Any) -> Scenario: ...

class Result:
    summary: dict[str, Any]
    steps: list[dict[str, Any]]
    nodes: npt.NDArray[np.float64]
    cells: npt.NDArray[np.int64]
    displacement: npt.NDArray[np.float64]
    deformed: npt.NDArray[np.float64]
    det_f: npt.NDArray[np.float64]
    density_ratio: npt.NDArray[np.float64]
    lambda1: npt.NDArray[np.float64]
    lambda2: npt.NDArray[np.float64]
    phase: npt.NDArray[np.int32]
    run_dir: str | None
    @staticmethod
    def load(run_dir: str) -> Result: ...
    def probe(
        self,
        points: Sequence[Sequence[float]] | None = None,
        frame: str = "reference",
        line: tuple[Sequence[float], Sequence[float]] | None = None,
        samples: int = 201,
    ) -> dict[str, npt.NDArray[Any]]: ...

def run(
    scenario: Scenario,
    out: str | os.PathLike[str] | None = None,
    progress: bool = True,
    threads: int | None = None,
) -> Result: ...
def strain_energy(
    f: npt.NDArray[np.float64], preset: str = "bistable"
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def landscape(
    preset: str = "bistable",
    fibre_law: str = "paper",
    stretches: Sequence[tuple[float, float]] | None = None,
) -> dict[str, Any]: ...
def sweep(spec: str, progress: bool = True, threads: int | None = None) -> list[dict[str, Any]]: ...
def to_frame(rows: list[dict[str, Any]]) -> Any: ...
def to_meshio(result: Result) -> Any: ...
def to_pyvista(result: Result, frame: str = "reference") -> Any: ...
