# syntax=docker/dockerfile:1
#
# auv_ray on the official Ray image: one image for the head and every worker of a cluster
# (KubeRay, `ray up`), and for running a sweep on a single machine.
#
# Build from the repository root (the build context must be the root, not docker/):
#
#   CPU:  docker build -f docker/Dockerfile -t REGISTRY/auv_ray:0.1.0-cpu .
#   GPU:  docker build -f docker/Dockerfile \
#           --build-arg RAY_IMAGE_TAG=2.60.0-py311-gpu --build-arg TORCH_VARIANT=cuda \
#           -t REGISTRY/auv_ray:0.1.0-gpu .
#
# Run:    docker run --rm REGISTRY/auv_ray:0.1.0-cpu           (prints the sweep CLI's help)
#         docker run --rm --gpus all --shm-size=8g -v "$PWD/results:/home/ray/auv_ray/results" \
#           REGISTRY/auv_ray:0.1.0-gpu python -m auv_ray.tune --sweep seeds --budget full
#         (--shm-size: Ray's object store lives in /dev/shm, which Docker limits to 64 MB)
#
# The base tag must match the Ray version pinned in pyproject.toml (ray[rllib,tune]==2.60.0) and
# Python 3.11; the cluster manifests in docker/ must use the same Ray version. `rayproject/ray-ml`
# images are deprecated (the last one is 2.49.x); the plain `rayproject/ray` image already ships
# ray[all] (RLlib, Tune, the dashboard and the job server).

ARG RAY_IMAGE_TAG=2.60.0-py311
FROM rayproject/ray:${RAY_IMAGE_TAG}

# Which torch wheel to install:
#   cpu  - the CPU-only wheel from the PyTorch CPU index (no CUDA libraries, a much smaller image)
#   cuda - PyPI's default torch wheel, which is built with CUDA and pulls NVIDIA's runtime wheels;
#          use it with a `-gpu` / `-cuXXX` base tag.
ARG TORCH_VARIANT=cpu
ARG TORCH_VERSION=2.13.0
ARG TORCH_CPU_INDEX_URL=https://download.pytorch.org/whl/cpu

# Headless rendering (pygame draws the observation images offscreen) and quiet installs.
ENV SDL_VIDEODRIVER=dummy \
    SDL_AUDIODRIVER=dummy \
    PYGAME_HIDE_SUPPORT_PROMPT=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /home/ray/auv_ray

# Freeze Ray and every package Ray depends on at the versions the base image was built with, so
# installing auv_ray cannot move any of them.
COPY --chown=ray:users docker/ray_constraints.py /home/ray/ray_constraints.py
RUN python /home/ray/ray_constraints.py > /home/ray/ray-constraints.txt \
    && grep -q '^ray==' /home/ray/ray-constraints.txt

# torch first, without its dependencies: they are resolved under the constraints in the next step.
RUN set -eu; \
    case "${TORCH_VARIANT}" in \
      cpu)  pip install --no-deps --index-url "${TORCH_CPU_INDEX_URL}" "torch==${TORCH_VERSION}" ;; \
      cuda) pip install --no-deps "torch==${TORCH_VERSION}" ;; \
      *)    echo "TORCH_VARIANT must be 'cpu' or 'cuda', got '${TORCH_VARIANT}'" >&2; exit 1 ;; \
    esac

# The project, editable so that the sweep files in tune_configs/ sit next to the package.
COPY --chown=ray:users pyproject.toml setup.py README.md ./
COPY --chown=ray:users auv_ray ./auv_ray
COPY --chown=ray:users tune_configs ./tune_configs
RUN pip install --constraint /home/ray/ray-constraints.txt --editable . \
    && torch_cuda="$(python -c 'import torch; print(torch.version.cuda or "none")')" \
    && case "${TORCH_VARIANT}:${torch_cuda}" in \
         cpu:none|cuda:[0-9]*) ;; \
         *) echo "torch has CUDA '${torch_cuda}', TORCH_VARIANT=${TORCH_VARIANT}" >&2; exit 1 ;; \
       esac \
    && python -m auv_ray.tune --help > /dev/null

CMD ["python", "-m", "auv_ray.tune", "--help"]
