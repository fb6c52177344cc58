# Renders an illum batch as a Kubernetes Indexed Job of 8 pods. Pod K (JOB_COMPLETION_INDEX = K)
# renders shard K of ILLUM_SHARD_COUNT = 8: keep ILLUM_SHARD_COUNT equal to `completions`.
#
#   kubectl apply -f docs/batch/k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete job/illum-batch --timeout=2h
#
# The image holds illum and the scenes (this repository's examples/ at /scenes; docs/batch.md has a
# Dockerfile). The images go to the volume claimed below, which all pods write at once, so it needs
# a storage class that offers ReadWriteMany (NFS, CephFS, a cloud file store).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: illum-renders
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 10Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: illum-batch
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: illum
          image: illum:latest
          # A shell, for the per-pod manifest name; `exec` leaves illum's exit status as the pod's.
          # --resume: a retried pod skips the images it already wrote.
          command: ["sh", "-c"]
          args:
            - >-
              exec illum batch /scenes/sweeps/orbit.toml
              --out /renders/orbit --resume
              --json /renders/orbit/manifest-$JOB_COMPLETION_INDEX.json
          env:
            - name: ILLUM_SHARD_COUNT
              value: "8"
            # The Vulkan loader and Mesa warn without a runtime dir.
            - name: XDG_RUNTIME_DIR
              value: /tmp
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
          volumeMounts:
            - name: renders
              mountPath: /renders
      volumes:
        - name: renders
          persistentVolumeClaim:
            claimName: illum-renders
