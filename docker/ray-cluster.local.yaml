# An auv_ray cluster on your own machines for `ray up` with Ray's on-premises `local` provider:
# the listed hosts run the image built from docker/Dockerfile; the head runs the Tune driver and
# the workers run the trials. Results go to a shared directory that every host mounts at
# /mnt/auv_ray (an NFS export, say), bind-mounted into the containers at the same path.
#
# Requirements on every host: Docker (plus the NVIDIA Container Toolkit on GPU hosts; Ray adds
# --runtime=nvidia by itself when it finds it), passwordless SSH from your laptop for `ssh_user`,
# and the shared directory mounted at /mnt/auv_ray.
#
#   pip install "ray[default]==2.60.0"   # on your laptop, once
#   ray get-auth-token --generate   # once: the cluster's token, in ~/.ray/auth_token
#   ray up docker/ray-cluster.local.yaml
#   ray exec docker/ray-cluster.local.yaml --tmux \
#     "python -m auv_ray.tune --sweep seeds --budget full --address auto \
#        --storage-path /mnt/auv_ray/results/seeds"
#   ray attach docker/ray-cluster.local.yaml --tmux   # watch the Tune progress table
#   ray down docker/ray-cluster.local.yaml            # stops Ray; results stay in /mnt/auv_ray
#
# The cluster is locked: Ray token authentication is on (RAY_AUTH_MODE=token in the containers,
# your ~/.ray/auth_token copied to every node), so the GCS, the dashboard and the Jobs API refuse
# requests without the token; without it anyone who reaches the head could run code on every
# node. The dashboard listens on the head's localhost only: open it with `ray dashboard <file>`
# (an SSH port-forward) and paste the token (`ray get-auth-token`) when it asks.
#
# Resume an interrupted sweep: run the same `ray exec` command with --resume added.
#
# What you must change (marked CHANGE below): the host addresses, the SSH user and key, the image,
# and the shared directory if it is not /mnt/auv_ray (then also in the command above).
cluster_name: auv-ray-onprem

provider:
  type: local
  head_ip: 192.168.1.10  # CHANGE: the head host
  worker_ips:  # CHANGE: the worker hosts
    - 192.168.1.11
    - 192.168.1.12

auth:
  ssh_user: auvray  # CHANGE
  ssh_private_key: ~/.ssh/id_ed25519  # CHANGE

# Keep every listed worker in the cluster.
min_workers: 2  # CHANGE: the number of worker_ips
max_workers: 2  # CHANGE: the number of worker_ips
upscaling_speed: 1.0
idle_timeout_minutes: 5

docker:
  image: REGISTRY/auv_ray:0.1.0-gpu  # CHANGE: your pushed image (the CPU build for CPU-only hosts)
  container_name: auv_ray
  pull_before_run: true
  run_options:
    - --ulimit nofile=65536:65536
    - --env RAY_AUTH_MODE=token  # token authentication for every Ray process on the node
    - --volume /mnt/auv_ray:/mnt/auv_ray  # the shared results directory, same path everywhere

# The cluster's token (create it once on your laptop: `ray get-auth-token --generate`), copied
# to every node; RAY_AUTH_MODE=token in the container makes every Ray process require it.
file_mounts:
  /home/ray/.ray/auth_token: ~/.ray/auth_token
cluster_synced_files: []
file_mounts_sync_continuously: false
rsync_exclude: []
rsync_filter: []

# Runs on each host before the container starts: refuse to start without the shared directory,
# since trials that move between hosts would not find their checkpoints.
initialization_commands:
  - >-
    mountpoint -q /mnt/auv_ray
    || { echo "mount the shared results directory at /mnt/auv_ray on $(hostname)" >&2; exit 1; }
# auv_ray is already installed in the image: nothing to set up in the containers.
setup_commands: []
head_setup_commands: []
worker_setup_commands: []

# --num-cpus=0 keeps trials off the head; drop it to use the head host for trials as well.
head_start_ray_commands:
  - ray stop
  - >-
    ulimit -c unlimited; ray start --head --port=6379
    --autoscaling-config=~/ray_bootstrap_config.yaml --num-cpus=0
worker_start_ray_commands:
  - ray stop
  - ray start --address=$RAY_HEAD_IP:6379
