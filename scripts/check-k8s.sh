#!/usr/bin/env bash
# The Kubernetes manifests (deploy/k8s) against the Kubernetes API schema, offline, with
# the kubernetes-validate package (its bundled schemas; --strict refuses unknown fields).
# No cluster runs here: the Indexed Job's index and retry semantics are exercised by the
# variables Kubernetes sets (tsmc-hil/tests/study.rs: the_indexed_job_runs_as_kubernetes_runs_it).
#   scripts/check-k8s.sh PYTHON   # a Python with kubernetes-validate installed
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:?usage: scripts/check-k8s.sh PYTHON}
# 1.30: the oldest release with backoffLimitPerIndex in its schema (beta since 1.29, and
# the Job API validated here), and 1.33
for version in 1.30.0 1.33.0; do
  "$py" -m kubernetes_validate --strict -k "$version" deploy/k8s/*.yaml
done
# the check can fail: a manifest with a field of the wrong type and an unknown field
bad="$(mktemp -d)/bad-job.yaml"
sed -e 's/completions: 16/completions: "16"/' -e 's/parallelism: 16/parallelism: 16\n  speed: 1/' deploy/k8s/sweep-job.yaml > "$bad"
if "$py" -m kubernetes_validate --strict -k 1.30.0 "$bad" > /dev/null 2>&1; then
  echo "check-k8s: a broken manifest passed the schema check: the check checks nothing" >&2
  exit 1
fi
echo "check-k8s: deploy/k8s/*.yaml valid against the Kubernetes 1.30 and 1.33 schemas (a broken one refused)"
