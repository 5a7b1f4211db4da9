# The thesis-scale seed sweep as one KubeRay RayJob (operator >= 1.5.1, CRD apiVersion ray.io/v1):
# KubeRay creates a cluster, runs the entrypoint on its head, and deletes the cluster when the
# sweep ends. The results stay on the shared volume.
#
#   kubectl apply -f docker/kuberay/rayjob.yaml
#   kubectl get rayjob auv-ray-seeds-full            # JOB STATUS: RUNNING -> SUCCEEDED
#   kubectl logs -f job/auv-ray-seeds-full           # the sweep's console (Tune progress table)
#
# Results: /mnt/auv_ray/results/seeds/<algorithm>/<trial>/ on the volume claim `auv-ray-results`
# (progress.csv, TensorBoard files and checkpoints). Copy them out while the finished cluster is
# still up (ttlSecondsAfterFinished), e.g.
#   kubectl cp <head-pod>:/mnt/auv_ray/results/seeds ./results/seeds
# or from any other pod that mounts the claim.
#
# The cluster is locked: Ray token authentication is on (`authOptions`); KubeRay generates the
# token into a Secret named like the RayJob's cluster and gives it to every Ray container and the
# submitter. The head's service is ClusterIP only. To open the dashboard:
#   CLUSTER=$(kubectl get rayjob auv-ray-seeds-full -o jsonpath='{.status.rayClusterName}')
#   kubectl get secret "$CLUSTER" -o jsonpath='{.data.auth_token}' | base64 -d   # the token
#   kubectl port-forward "svc/$CLUSTER-head-svc" 8265:8265      # http://127.0.0.1:8265
# Operators older than 1.5.1 ignore `authOptions`: see raycluster.yaml for the manual Secret.
#
# Resume an interrupted sweep: delete the RayJob, add --resume to the entrypoint, apply again;
# finished trials are not rerun and unfinished ones continue from their last checkpoint.
#
# What you must change (marked CHANGE below): the images, the storage class of the volume claim
# (ReadWriteMany: NFS, EFS, Filestore, ...; or an object store, see raycluster.yaml), the worker
# group's size and resources, and the tolerations of your GPU node pool.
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
      storage: 200Gi
---
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: auv-ray-seeds-full
spec:
  entrypoint: >-
    python -m auv_ray.tune --sweep seeds --budget full
    --storage-path /mnt/auv_ray/results/seeds
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 600  # keep the finished cluster 10 minutes for inspection
  submitterPodTemplate:
    spec:
      restartPolicy: Never
      containers:
        - name: ray-job-submitter
          image: REGISTRY/auv_ray:0.1.0-cpu  # CHANGE: your pushed image (CPU build is enough)
  rayClusterSpec:
    rayVersion: "2.60.0"  # must equal the Ray version in the image (pyproject.toml pins it)
    authOptions:
      mode: token  # every Ray request needs the cluster's token (see the header)
    enableInTreeAutoscaling: true
    headGroupSpec:
      serviceType: ClusterIP  # no LoadBalancer / NodePort: reach the dashboard by port-forward
      rayStartParams:
        num-cpus: "0"  # the head runs the Tune driver only; trials go to the GPU workers
        # All interfaces inside the pod, so that the operator and the submitter reach the job
        # server through the ClusterIP service; token authentication guards every request.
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
                    nvidia.com/gpu: 1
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
