# A long-lived auv_ray cluster on Kubernetes (KubeRay operator >= 1.5.1, CRD apiVersion ray.io/v1),
# plus a one-shot Job that submits the thesis-scale seed sweep to it.
#
#   kubectl apply -f docker/kuberay/raycluster.yaml
#   kubectl logs -f job/auv-ray-submit-seeds          # the submission id
#   kubectl port-forward svc/auv-ray-head-svc 8265:8265
#   export RAY_AUTH_MODE=token
#   export RAY_AUTH_TOKEN=$(kubectl get secret auv-ray -o jsonpath='{.data.auth_token}' | base64 -d)
#   ray job logs --address http://127.0.0.1:8265 --follow auv-ray-seeds-full
#
# The cluster is locked: Ray token authentication is on (`authOptions`), so every request to the
# GCS, the dashboard and the Jobs API needs the cluster's token; without it anyone who reaches the
# head could run code on every node. KubeRay generates the token into the Secret named like the
# cluster (`auv-ray`) and gives it to every Ray container. The head's service is ClusterIP only:
# the dashboard is reachable inside the Kubernetes cluster and through `kubectl port-forward`,
# never from outside. Operators older than 1.5.1 ignore `authOptions`; there, create the Secret
# yourself (kubectl create secret generic auv-ray --from-literal=auth_token=$(openssl rand -hex 32))
# and give every container below the environment variables RAY_AUTH_MODE=token and RAY_AUTH_TOKEN
# (valueFrom.secretKeyRef: name auv-ray, key auth_token), as the submit Job at the end does.
#
# To run something else, delete the Job document below and submit by hand through the port-forward:
#   ray job submit --address http://127.0.0.1:8265 -- \
#     python -m auv_ray.tune --sweep seeds --budget full --storage-path /mnt/auv_ray/results/seeds
#
# Results: every trial's progress.csv, TensorBoard files and checkpoints land on the shared volume
# under <storage-path>/<algorithm>/<trial>/ (one storage path per sweep, as the default
# ./results/<sweep> locally). To resume an interrupted sweep, submit the same command
# with --resume added. For a one-off sweep whose cluster is torn down afterwards, use rayjob.yaml.
#
# What you must change (marked CHANGE below):
#   - image: the image built from docker/Dockerfile and pushed to a registry your nodes can pull
#     from (GPU build for the workers; the head may use the CPU build).
#   - storageClassName of the volume claim: a class that provides ReadWriteMany volumes (NFS,
#     EFS, Filestore, Azure Files, CephFS). Every pod mounts it at /mnt/auv_ray, so trials that
#     move between nodes find their checkpoints. Without such a class, use an object store
#     instead: drop the volume, pass --storage-path s3://BUCKET/auv_ray (or gs://...) and give
#     the pods credentials (IRSA / workload identity or AWS_* environment variables).
#   - worker group size, CPU/memory/GPU per worker, and the tolerations/nodeSelector of your GPU
#     node pool.
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: auv-ray-results
spec:
  accessModes:
    - ReadWriteMany
  storageClassName: nfs-client  # CHANGE: a ReadWriteMany storage class of your cluster
  resources:
    requests:
      storage: 200Gi  # CHANGE: 5 seeds x 2 algorithms at full budget with checkpoints
---
apiVersion: ray.io/v1
kind: RayCluster
metadata:
  name: auv-ray
spec:
  rayVersion: "2.60.0"  # must equal the Ray version in the image (pyproject.toml pins it)
  authOptions:
    mode: token  # every Ray request needs the token in the Secret `auv-ray` (see the header)
  enableInTreeAutoscaling: true
  headGroupSpec:
    serviceType: ClusterIP  # no LoadBalancer / NodePort: reach the dashboard by port-forward
    rayStartParams:
      # No trial actors on the head: it runs the Tune driver, the GCS and the dashboard/job server.
      num-cpus: "0"
      # Inside the pod on all interfaces so that the operator and the submit Job reach it through
      # the ClusterIP service; token authentication guards every request.
      dashboard-host: "0.0.0.0"
    template:
      spec:
        securityContext:
          # The image's `ray` user (uid 1000, gid 100) writes the volume. NFS volumes ignore
          # fsGroup: export the share writable for uid 1000 instead.
          fsGroup: 100
        containers:
          - name: ray-head
            image: REGISTRY/auv_ray:0.1.0-gpu  # CHANGE: your pushed image
            resources:
              requests:
                cpu: "4"
                memory: 16Gi
              limits:
                cpu: "4"
                memory: 16Gi
            ports:
              - containerPort: 6379
                name: gcs-server
              - containerPort: 8265
                name: dashboard
              - containerPort: 10001
                name: client
            volumeMounts:
              - name: results
                mountPath: /mnt/auv_ray
        volumes:
          - name: results
            persistentVolumeClaim:
              claimName: auv-ray-results
  workerGroupSpecs:
    # At full budget a DreamerV2 trial reserves 1 CPU + 1 GPU and a PPO trial 9 CPUs (8 env
    # runners); a 16-CPU, 1-GPU worker fits one of each. `--dry-run` prints these numbers.
    - groupName: gpu
      replicas: 2
      minReplicas: 0
      maxReplicas: 10  # CHANGE
      rayStartParams: {}
      template:
        spec:
          securityContext:
            fsGroup: 100
          containers:
            - name: ray-worker
              image: REGISTRY/auv_ray:0.1.0-gpu  # CHANGE: your pushed GPU image
              resources:
                requests:
                  cpu: "16"
                  memory: 64Gi
                  nvidia.com/gpu: 1
                limits:
                  cpu: "16"
                  memory: 64Gi
                  nvidia.com/gpu: 1  # KubeRay advertises this as the node's Ray GPU resource
              volumeMounts:
                - name: results
                  mountPath: /mnt/auv_ray
          volumes:
            - name: results
              persistentVolumeClaim:
                claimName: auv-ray-results
          tolerations:  # CHANGE: match the taints of your GPU node pool
            - key: nvidia.com/gpu
              operator: Exists
              effect: NoSchedule
---
# Submits the sweep once the head's job server answers, then exits; the sweep itself runs as a
# Ray job on the head and outlives this pod. A fixed submission id keeps a retried pod from
# starting the sweep twice.
apiVersion: batch/v1
kind: Job
metadata:
  name: auv-ray-submit-seeds
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: submit
          image: REGISTRY/auv_ray:0.1.0-cpu  # CHANGE: your pushed image (CPU build is enough)
          env:
            - name: RAY_DASHBOARD_ADDRESS
              value: http://auv-ray-head-svc:8265
            # The cluster's token, from the Secret KubeRay creates for `authOptions`.
            - name: RAY_AUTH_MODE
              value: token
            - name: RAY_AUTH_TOKEN
              valueFrom:
                secretKeyRef:
                  name: auv-ray
                  key: auth_token
          command:
            - bash
            - -c
            - |
              until ray job list --address "$RAY_DASHBOARD_ADDRESS" > /dev/null 2>&1; do sleep 10; done
              ray job status --address "$RAY_DASHBOARD_ADDRESS" auv-ray-seeds-full > /dev/null 2>&1 \
                || exec ray job submit --address "$RAY_DASHBOARD_ADDRESS" --no-wait \
                     --submission-id auv-ray-seeds-full -- "$@"
            - submit-sweep
            - python
            - -m
            - auv_ray.tune
            - --sweep
            - seeds
            - --budget
            - full
            - --storage-path
            - /mnt/auv_ray/results/seeds
