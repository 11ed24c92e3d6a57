"""deploy/ as a cluster reads it: the Kubernetes manifests against Kubernetes' own schemas
(kubernetes-validate, strict: no field the API would drop), the Slurm script through shellcheck."""

import shutil
import subprocess
from pathlib import Path

import kubernetes_validate
import pytest
import yaml

DEPLOY = Path(__file__).parents[2] / "deploy"
MANIFESTS = sorted((DEPLOY / "k8s").glob("*.yaml"))


@pytest.mark.parametrize("path", MANIFESTS, ids=lambda p: p.name)
def test_every_kubernetes_manifest_fits_the_api_schema(path):
    documents = [d for d in yaml.safe_load_all(path.read_text()) if d]
    assert documents, f"{path.name} holds no resource"
    for document in documents:
        kubernetes_validate.validate(document, kubernetes_validate.latest_version(), strict=True)


def test_a_manifest_with_a_misspelt_field_is_refused():
    # the check can fail: a typo the API server would drop silently is an error here
    document = next(yaml.safe_load_all((DEPLOY / "k8s" / "actors.yaml").read_text()))
    document["spec"]["replica"] = document["spec"].pop("replicas", 1)
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(document, kubernetes_validate.latest_version(), strict=True)


def test_the_slurm_script_passes_shellcheck():
    shellcheck = shutil.which("shellcheck") or str(
        Path(__import__("sys").executable).parent / "shellcheck"
    )
    result = subprocess.run([shellcheck, str(DEPLOY / "slurm" / "train.sbatch")],
                            capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 0, result.stdout
