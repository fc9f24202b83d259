# A tsmc study as a Kubernetes Indexed Job: pod K of N runs the runs with index mod N = K
# (tsmc-hil reads K from JOB_COMPLETION_INDEX, which Kubernetes sets in every pod of an
# Indexed Job; N is --shards) into the shared volume; then the merge Job.
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete job/tsmc-study --timeout=1h
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# The image is one with tsmc-hil on its PATH (build: `cargo install --path tsmc-hil`
# in a Rust image); the volume claim `tsmc-study` is a ReadWriteMany volume. A pod that
# fails is retried (backoffLimitPerIndex) with --resume, so it keeps what it finished.
apiVersion: batch/v1
kind: Job
metadata:
  name: tsmc-study
spec:
  completions: 16
  parallelism: 16
  completionMode: Indexed
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: tsmc:latest
          command: ["tsmc-hil"]
          args:
            - sweep
            - --quiet
            - --no-plots
            - --resume
            - --out=/study
            - --shards=16
            - --sample=arm.m2=relative:±20%
            - --sample=plant.coulomb=uniform:0:0.2
            - --runs=1000
            - --sample-seed=1
            - --link=ideal
          resources:
            requests: { cpu: "2" }
          volumeMounts:
            - { name: study, mountPath: /study }
      volumes:
        - name: study
          persistentVolumeClaim: { claimName: tsmc-study }
