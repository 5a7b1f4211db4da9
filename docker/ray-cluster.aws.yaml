# An auv_ray cluster on AWS EC2 for `ray up` (Ray's cluster launcher): a CPU head that runs the
# Tune driver and autoscaled GPU workers that run the trials, all in the image built from
# docker/Dockerfile. Results go to S3, which every node reaches.
#
#   pip install "ray[default]==2.60.0" boto3   # on your laptop, once
#   ray get-auth-token --generate   # once: the cluster's token, in ~/.ray/auth_token
#   ray up docker/ray-cluster.aws.yaml
#   ray exec docker/ray-cluster.aws.yaml --tmux \
#     "python -m auv_ray.tune --sweep seeds --budget full --address auto \
#        --storage-path s3://YOUR-BUCKET/auv_ray/results/seeds"
#   ray attach docker/ray-cluster.aws.yaml --tmux   # the Tune progress table (Ctrl-b d detaches)
#   ray dashboard docker/ray-cluster.aws.yaml        # http://127.0.0.1:8265
#   ray down docker/ray-cluster.aws.yaml             # results stay in the bucket
#
# The cluster is locked: Ray token authentication is on (RAY_AUTH_MODE=token in the containers,
# your ~/.ray/auth_token copied to every node), so the GCS, the dashboard and the Jobs API refuse
# requests without the token; without it anyone who reaches the head could run code on every
# node. The dashboard listens on the head's localhost only: open it with `ray dashboard <file>`
# (an SSH port-forward) and paste the token (`ray get-auth-token`) when it asks.
#
# Resume an interrupted sweep: run the same `ray exec` command with --resume added.
# Read results locally: `aws s3 sync s3://YOUR-BUCKET/auv_ray/results/seeds ./results/seeds`.
#
# What you must change (marked CHANGE below): the bucket in the command above (and in the
# instance profile's policy), the image, region and zones, the instance profile, the AMI, and the
# instance types / worker counts.
cluster_name: auv-ray

# Upper bound on GPU workers; one trial per GPU worker runs at a time.
max_workers: 10  # CHANGE
upscaling_speed: 1.0
idle_timeout_minutes: 10

docker:
  image: REGISTRY/auv_ray:0.1.0-gpu  # CHANGE: your pushed GPU image (docker/Dockerfile)
  head_image: REGISTRY/auv_ray:0.1.0-cpu  # CHANGE: your pushed CPU image (or the GPU one)
  container_name: auv_ray
  pull_before_run: true
  run_options:
    - --ulimit nofile=65536:65536
    - --env RAY_AUTH_MODE=token  # token authentication for every Ray process on the node

provider:
  type: aws
  region: us-west-2  # CHANGE
  availability_zone: us-west-2a,us-west-2b  # CHANGE: zones that offer the GPU instance type
  cache_stopped_nodes: false

auth:
  ssh_user: ubuntu

available_node_types:
  ray.head.default:
    # The head advertises no CPUs so that trials never land on it.
    resources: {"CPU": 0}
    node_config:
      InstanceType: m5.2xlarge
      # CHANGE: an Ubuntu AMI with Docker, e.g. AWS "Deep Learning Base OSS Nvidia Driver GPU AMI
      # (Ubuntu 22.04)" for your region; Ray's built-in default AMI is outdated.
      ImageId: ami-0123456789abcdef0
      # CHANGE: an instance profile allowed to launch EC2 workers and to read/write the bucket.
      IamInstanceProfile:
        Arn: arn:aws:iam::123456789012:instance-profile/auv-ray-head
      BlockDeviceMappings:
        - DeviceName: /dev/sda1
          Ebs:
            VolumeSize: 200
  ray.worker.gpu:
    min_workers: 0
    max_workers: 10  # CHANGE
    # CPU and GPU counts are detected from the instance type (g5.4xlarge: 16 vCPUs, 1 A10G).
    # At full budget a DreamerV2 trial reserves 1 CPU + 1 GPU and a PPO trial 9 CPUs (8 env
    # runners): one of each fits a worker. `python -m auv_ray.tune ... --dry-run` prints these.
    resources: {}
    node_config:
      InstanceType: g5.4xlarge  # CHANGE
      ImageId: ami-0123456789abcdef0  # CHANGE: same AMI as the head (NVIDIA driver + Docker)
      # CHANGE: an instance profile allowed to read/write the bucket.
      IamInstanceProfile:
        Arn: arn:aws:iam::123456789012:instance-profile/auv-ray-worker
      BlockDeviceMappings:
        - DeviceName: /dev/sda1
          Ebs:
            VolumeSize: 200
      # Spot workers are cheaper; a reclaimed worker's trial restarts from its last checkpoint
      # (the sweeps set Tune's FailureConfig). Remove these two lines for on-demand workers.
      InstanceMarketOptions:
        MarketType: spot

head_node_type: ray.head.default

# The cluster's token (create it once on your laptop: `ray get-auth-token --generate`), copied
# to every node; RAY_AUTH_MODE=token in the container makes every Ray process require it.
file_mounts:
  /home/ray/.ray/auth_token: ~/.ray/auth_token
cluster_synced_files: []
file_mounts_sync_continuously: false
rsync_exclude: []
rsync_filter: []

# auv_ray is already installed in the image: nothing to set up on the nodes.
initialization_commands: []
setup_commands: []
head_setup_commands:
  - pip install --quiet "boto3>=1.28"  # the autoscaler on the head launches workers with it
worker_setup_commands: []

head_start_ray_commands:
  - ray stop
  - >-
    ulimit -n 65536; ray start --head --port=6379 --object-manager-port=8076
    --autoscaling-config=~/ray_bootstrap_config.yaml --num-cpus=0
worker_start_ray_commands:
  - ray stop
  - ulimit -n 65536; ray start --address=$RAY_HEAD_IP:6379 --object-manager-port=8076
