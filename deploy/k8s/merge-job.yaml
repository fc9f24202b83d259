# Merges the parts of deploy/k8s/sweep-job.yaml into /study/sweep.csv (refuses, naming
# them, when a part or a run index is missing or twice).
apiVersion: batch/v1
kind: Job
metadata:
  name: tsmc-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: tsmc:latest
          command: ["tsmc-hil", "sweep", "merge", "/study"]
          volumeMounts:
            - { name: study, mountPath: /study }
      volumes:
        - name: study
          persistentVolumeClaim: { claimName: tsmc-study }
