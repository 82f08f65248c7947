# Sourced by ./run.sh and ./test.sh: makes sure the Debian packages the build needs are
# installed. As root it installs what is missing; otherwise it prints the apt line.
SB_PACKAGES=(
  cmake g++ clang pkg-config make
  libglfw3-dev libimgui-dev libglm-dev libhidapi-dev libopenal-dev libopenmesh-dev
  nlohmann-json3-dev libstb-dev libgtest-dev libgmock-dev libbenchmark-dev
  libgl1-mesa-dri xvfb xauth sox espeak-ng
  libclang-rt-14-dev geomview regina-normal regina-normal-dev
  libmosquitto-dev mosquitto
)

sb_missing_packages() {
  local p missing=()
  for p in "${SB_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  echo "${missing[@]}"
}

sb_ensure_packages() {
  local missing
  missing=$(sb_missing_packages)
  [ -z "$missing" ] && return 0
  if [ "$(id -u)" -eq 0 ]; then
    echo "shadowbench: installing Debian packages: $missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq --no-install-recommends $missing
  else
    echo "shadowbench: these Debian packages are missing: $missing" >&2
    echo "Install them with:" >&2
    echo "  sudo apt-get install -y $missing" >&2
    return 1
  fi
}
