"""The documentation notebook docs/tour.ipynb runs from top to bottom, and is committed without outputs."""

import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tour.ipynb"


def _code_cells(nb):
    return [cell for cell in nb.cells if cell.cell_type == "code"]


def test_tour_notebook_is_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    cells = _code_cells(nb)
    assert cells
    for i, cell in enumerate(cells):
        assert cell.outputs == [], f"code cell {i} has outputs: clear them before committing"
        assert cell.execution_count is None, f"code cell {i} has an execution count: clear it before committing"


def test_tour_notebook_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    # the kernel is this interpreter (its ipykernel), started in tmp_path: files the notebook writes land there;
    # 300 s per cell leaves room for numba compiling the kernels on a cold cache
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}},
        allow_errors=False,
    )
    client.kernel_manager_class = _this_interpreter_kernel_manager()
    client.execute()
    for i, cell in enumerate(_code_cells(nb)):
        errors = [out for out in cell.outputs if out.output_type == "error"]
        assert not errors, f"code cell {i}: {errors[0].ename}: {errors[0].evalue}"
        assert cell.execution_count is not None


def _this_interpreter_kernel_manager():
    """A kernel manager that starts ``sys.executable -m ipykernel_launcher`` whatever kernelspec is installed."""
    from jupyter_client.manager import KernelManager

    class ThisInterpreter(KernelManager):
        @property
        def kernel_spec(self):
            spec = super().kernel_spec
            spec.argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
            return spec

    return ThisInterpreter
