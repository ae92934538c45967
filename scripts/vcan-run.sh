#!/usr/bin/env bash
# vcan-run.sh [--timeout S] [--rw DIR]... SCRIPT [ARGS...]
#
# Runs `bash SCRIPT ARGS...` in the current working directory where a SocketCAN interface vcan0
# exists and LCM multicast works on loopback; passes SCRIPT's stdout through to stdout and its
# stderr to stderr, and exits with SCRIPT's exit status. Two ways, the first that works:
#   native  vcan0 exists here, or `ip link add dev vcan0 type vcan` works (a stock kernel, root);
#           what vcan-run creates (vcan0, the multicast route on lo) it removes afterwards.
#   qemu    Debian's generic kernel under qemu-system-x86_64 -accel tcg (never KVM: a stock
#           kernel hangs on this host's paravirtual /dev/kvm), with an initramfs of busybox and
#           the CAN and 9p modules. The guest sees the host's root read-only over virtio-9p and
#           chroots into it (the project's binaries, bash, can-utils, the venv run unchanged), with
#           tmpfs on /tmp, /run, /dev/shm, and DIR (default: the repository's build/, or the whole
#           repository when it lies in one of those) writable.
#           So a SCRIPT outside the repository must not live in /tmp, /run or /dev/shm. The kernel and modules are fetched
#           once with apt-get download and cached under build/vm/ (rm -rf build/vm to refresh).
#           The guest's console (kernel messages, SCRIPT's stderr) comes to stderr.
#
# Options:
#   --timeout S   kill SCRIPT after S seconds (default 300): exit 124 with a message
#   --rw DIR      qemu: make DIR writable in the guest (repeatable; default the repo's build/)
# SCRIPT's stdin is /dev/null both ways.
# Environment: VCAN_RUN_MODE=auto|native|qemu (default auto) forces a way, e.g. to test qemu on
# a machine that has vcan; VCAN_RUN_GRACE_S (default 90): what qemu gets beyond --timeout for
# boot and power-off before it is killed as hung.
#
# Exit status: SCRIPT's; 124 when it timed out; 77 when neither way can be had here (one line
# "vcan-run: skip: REASON" on stderr, for `ok - ... # SKIP REASON`); 125 when the machinery
# failed (the guest panicked or hung, qemu died); 2 for bad usage.
set -uo pipefail

prog=vcan-run
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
vm=$here/build/vm
say() { echo "$prog: $*" >&2; }
usage() { sed -n '2p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}/usage: /' >&2; exit 2; }

timeout_s=300
rw_dirs=()
while [ $# -gt 0 ]; do
  case $1 in
    --timeout) [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || { say "--timeout wants whole seconds > 0: ${2:-}"; exit 2; }
               timeout_s=$2; shift 2 ;;
    --rw) [ -d "${2:-}" ] || { say "--rw wants an existing directory: ${2:-}"; exit 2; }
          rw_dirs+=("$(cd "$2" && pwd -P)"); shift 2 ;;
    --help|-h) usage ;;
    --) shift; break ;;
    -*) say "unknown option $1"; usage ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] || usage
script=$1; shift
[ -f "$script" ] || { say "no script $script"; exit 2; }
mode=${VCAN_RUN_MODE:-auto}
case $mode in auto|native|qemu) ;; *) say "VCAN_RUN_MODE wants auto, native or qemu: $mode"; exit 2 ;; esac
grace_s=${VCAN_RUN_GRACE_S:-90}
[[ $grace_s =~ ^[1-9][0-9]*$ ]] || { say "VCAN_RUN_GRACE_S wants whole seconds > 0: $grace_s"; exit 2; }

# ---------------------------------------------------------------------------------------------
# native

native_vcan0=""         # "existing" or "created" once vcan0 is usable
native_route=0          # 1 when we added the multicast route
native_cleanup() {
  [ "$native_vcan0" = created ] && ip link del dev vcan0 2>/dev/null
  [ $native_route = 1 ] && ip route del 239.0.0.0/8 dev lo 2>/dev/null
  return 0
}

# native_setup: makes vcan0 and a multicast route usable here, or says why not (returns 1).
native_why=""
native_setup() {
  if ip -d -o link show dev vcan0 2>/dev/null | grep -qw vcan; then
    native_vcan0=existing
    ip -o link show dev vcan0 | grep -q '[<,]UP[,>]' || ip link set up vcan0 2>/dev/null ||
      { native_why="vcan0 exists but is down and cannot be set up"; return 1; }
  else
    command -v modprobe >/dev/null && modprobe -q vcan 2>/dev/null
    local err
    if ! err=$(ip link add dev vcan0 type vcan 2>&1); then
      native_why="no native vcan (ip link add dev vcan0 type vcan: ${err//$'\n'/ })"; return 1
    fi
    native_vcan0=created
    ip link set vcan0 txqueuelen 1000 && ip link set up vcan0 ||
      { native_why="cannot set up the new vcan0"; return 1; }
  fi
  if ! ip route get 239.255.76.67 >/dev/null 2>&1; then
    ip link set lo up 2>/dev/null && ip route add 239.0.0.0/8 dev lo 2>/dev/null ||
      { native_why="no multicast route and cannot add one on lo (not root?)"; return 1; }
    native_route=1
  fi
}

run_native() {
  say "native vcan0 ($native_vcan0)"
  # VCANRUN_GUEST=1 says "in the guest" (tests/vm/guest.sh sets it): never so here.
  env -u VCANRUN_GUEST timeout -k 5 "$timeout_s" bash "$script" "$@" </dev/null &
  local child=$! rc
  trap 'kill -TERM $child 2>/dev/null; say "interrupted"; exit 130' INT TERM
  wait $child; rc=$?
  [ $rc = 124 ] && say "$script timed out after $timeout_s s"
  return $rc
}

# ---------------------------------------------------------------------------------------------
# qemu

qemu_why=""
# The generic flavour: linux-image-cloud-amd64 has no CAN.
kernel_meta=linux-image-amd64
# What the guest needs: CAN (raw, bcm, gw; vcan), the 9p filesystem over virtio-pci.
wanted_modules=(can_raw can_bcm can_gw vcan 9p 9pnet_virtio virtio_pci)
module_dirs=(kernel/net/can kernel/drivers/net/can/dev kernel/drivers/net/can/vcan.ko kernel/fs/9p
             kernel/net/9p kernel/fs/netfs kernel/fs/fscache kernel/drivers/virtio
             modules.builtin)

# fetch_kernel: build/vm/kernel -> build/vm/linux-KVER with vmlinuz and lib/modules/KVER/...
fetch_kernel() {
  local pkg tmp deb kver dest p
  for p in apt-cache apt-get dpkg-deb; do
    command -v $p >/dev/null || { qemu_why="no cached kernel and no $p to fetch one"; return 1; }
  done
  pkg=$(apt-cache depends "$kernel_meta" 2>/dev/null | awk '/Depends: linux-image-[0-9]/ { print $2; exit }')
  if [ -z "$pkg" ] && [ "$(id -u)" = 0 ]; then
    apt-get update -q >/dev/null 2>&1
    pkg=$(apt-cache depends "$kernel_meta" 2>/dev/null | awk '/Depends: linux-image-[0-9]/ { print $2; exit }')
  fi
  [ -n "$pkg" ] || { qemu_why="apt-cache knows no $kernel_meta (apt-get update?)"; return 1; }
  kver=${pkg#linux-image-}
  say "fetching $pkg into build/vm (once)"
  tmp=$(mktemp -d "$vm/fetch.XXXXXX") || return 1
  # apt-get download as root warns that _apt cannot write here: harmless, kept out of sight.
  if ! (cd "$tmp" && apt-get download -q "$pkg" >download.log 2>&1); then
    qemu_why="apt-get download $pkg failed: $(grep -m1 '^E:' "$tmp/download.log")"
    rm -rf "$tmp"; return 1
  fi
  deb=$(echo "$tmp"/*.deb)
  dest=$tmp/linux-$kver
  mkdir -p "$dest"
  local pats=("./boot/vmlinuz-$kver")
  for p in "${module_dirs[@]}"; do pats+=("./lib/modules/$kver/$p"); done
  if ! dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$dest" "${pats[@]}"; then
    qemu_why="cannot extract the kernel and modules from $deb"; rm -rf "$tmp"; return 1
  fi
  mv "$dest/boot/vmlinuz-$kver" "$dest/vmlinuz" && rmdir "$dest/boot"
  unpack_vmlinux "$dest/vmlinuz" "$dest/vmlinux" ||
    say "cannot unpack vmlinux from vmlinuz: booting the compressed kernel (about 3 s slower)"
  rm -rf "$vm/linux-$kver" && mv "$dest" "$vm/linux-$kver" && ln -sfn "linux-$kver" "$vm/kernel"
  rm -rf "$tmp"
}

# unpack_vmlinux VMLINUZ VMLINUX: the kernel ELF inside the bzImage. qemu boots it directly by
# its PVH entry point, which skips the BIOS and a decompression that takes ~3 s under TCG.
unpack_vmlinux() {
  command -v python3 >/dev/null || return 1
  python3 - "$1" "$2" <<'PY'
import lzma, sys
image = open(sys.argv[1], "rb").read()
start = image.find(b"\xfd7zXZ\x00")            # Debian's kernels are xz-compressed
if start < 0:
    sys.exit(1)
elf = lzma.LZMADecompressor().decompress(image[start:])
if elf[:4] != b"\x7fELF":
    sys.exit(1)
open(sys.argv[2], "wb").write(elf)
PY
}

# module_depends KO: the module names in its depends= field, space separated.
module_depends() {
  local sec
  sec=$(mktemp) || return 1
  objcopy -O binary -j .modinfo "$1" "$sec" || { rm -f "$sec"; return 1; }
  tr '\0' '\n' <"$sec" | sed -n 's/^depends=//p' | tr ',' ' '
  rm -f "$sec"
}

# module_order KDIR: the wanted modules and what they depend on, dependencies first (the .deb
# has no modules.dep: each module's depends= says it). Names with _ for -, as the kernel does.
module_order() {
  local kdir=$1 f n
  declare -A file=() builtin=() seen=()
  while read -r f; do n=$(basename "$f" .ko); file[${n//-/_}]=$f; done < <(find "$kdir" -name '*.ko')
  if [ -f "$kdir/modules.builtin" ]; then
    while read -r f; do n=$(basename "$f" .ko); builtin[${n//-/_}]=1; done <"$kdir/modules.builtin"
  fi
  visit() {
    local m=${1//-/_} d
    [ -n "${seen[$m]:-}${builtin[$m]:-}" ] && return 0
    [ -n "${file[$m]:-}" ] || { echo "module $m is needed but not in the kernel package" >&2; return 1; }
    seen[$m]=1
    for d in $(module_depends "${file[$m]}"); do visit "$d" || return 1; done
    echo "$m ${file[$m]}"
  }
  for n in "${wanted_modules[@]}"; do visit "$n" || return 1; done
}

# build_initrd KDIR INITRD: a gzip newc cpio of busybox-static, the modules and tests/vm/init
# (qemu_prepare rebuilds it when tests/vm/init or this script is newer).
build_initrd() {
  local kdir=$1 initrd=$2 bb d name order
  bb=$(command -v busybox) || { qemu_why="no busybox (apt-get install busybox-static)"; return 1; }
  if ldd "$bb" >/dev/null 2>&1; then qemu_why="$bb is not static (apt-get install busybox-static)"; return 1; fi
  command -v cpio >/dev/null || { qemu_why="no cpio"; return 1; }
  d=$(mktemp -d "$vm/initrd.XXXXXX") || return 1
  mkdir -p "$d"/{bin,dev,proc,sys,root,modules}
  cp "$bb" "$d/bin/busybox"
  # Every applet but busybox itself (a link named busybox would replace the binary).
  for name in $("$bb" --list); do [ "$name" = busybox ] || ln -s busybox "$d/bin/$name"; done
  order=$(module_order "$kdir/lib/modules") || { qemu_why="kernel modules: see above"; rm -rf "$d"; return 1; }
  while read -r name f; do cp "$f" "$d/modules/$name.ko"; echo "$name"; done <<<"$order" >"$d/modules/order"
  cp "$here/tests/vm/init" "$d/init" && chmod 755 "$d/init"
  (cd "$d" && find . | cpio -o -H newc --quiet | gzip -1) >"$initrd.tmp" && mv "$initrd.tmp" "$initrd"
  local rc=$?
  rm -rf "$d"
  [ $rc = 0 ] || qemu_why="cannot write $initrd"
  return $rc
}

# qemu_prepare: sets kdir, kver, initrd, or qemu_why.
qemu_prepare() {
  [ "$(uname -m)" = x86_64 ] || { qemu_why="the qemu way shares this host's x86_64 root: $(uname -m) here"; return 1; }
  command -v qemu-system-x86_64 >/dev/null || { qemu_why="no qemu-system-x86_64 (apt-get install qemu-system-x86)"; return 1; }
  command -v objcopy >/dev/null || { qemu_why="no objcopy (binutils) to read module dependencies"; return 1; }
  mkdir -p "$vm" || { qemu_why="cannot create $vm"; return 1; }
  exec 9>"$vm/.lock" && flock 9        # parallel runs share one download and one initramfs
  if [ ! -f "$vm/kernel/vmlinuz" ]; then fetch_kernel || return 1; fi
  kdir=$(cd "$vm/kernel" && pwd -P)
  kver=${kdir##*/linux-}
  kernel=$kdir/vmlinux
  [ -f "$kernel" ] || kernel=$kdir/vmlinuz
  initrd=$vm/initrd-$kver.cpio.gz
  if [ ! -f "$initrd" ] || [ "$here/tests/vm/init" -nt "$initrd" ] || [ "${BASH_SOURCE[0]}" -nt "$initrd" ]; then
    build_initrd "$kdir" "$initrd" || return 1
  fi
  exec 9>&-
}

# guest_visible PATH: PATH is not hidden by the guest's tmpfs on /tmp, /run, /dev/shm (or it
# lies in a --rw folder), and has no comma (qemu's option syntax).
guest_visible() {
  local p=$1 d
  [[ $p == *,* ]] && { say "qemu cannot share a path with a comma: $p"; return 1; }
  for d in "${rw_dirs[@]}"; do [[ $p == "$d" || $p == "$d"/* ]] && return 0; done
  case $p in
    /tmp|/tmp/*|/run|/run/*|/dev/shm|/dev/shm/*)
      say "$p is in a folder the guest replaces by a tmpfs: use another place or --rw"; return 1 ;;
  esac
}

# console_filter START NONCE: the guest's console to stderr without \r; the guest's ready line
# becomes "vcan-run: qemu, kernel K, boot N s" (from qemu's start, on this host's clock).
console_filter() {
  local start=$1 nonce=$2 line now
  while IFS= read -r line || [ -n "$line" ]; do
    line=${line%$'\r'}
    if [[ $line == *"] reboot: Power down" ]]; then
      continue                   # the guest's normal end: noise
    elif [ "$line" = "@vcan-run-ready@$nonce" ]; then
      now=$(date +%s%N)
      say "qemu, kernel $kver, boot $(( (now - start) / 1000000000 )).$(( (now - start) / 100000000 % 10 )) s"
    else
      printf '%s\n' "$line" >&2
    fi
  done
}

job=""
run_qemu() {
  local nonce i n shares=() start rc qrc elapsed
  job=$(mktemp -d /tmp/vcan-run.XXXXXX) || { say "cannot make a job folder in /tmp"; return 125; }
  trap 'rm -rf "$job"' EXIT
  nonce=$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')
  # default: the repository's build/ writable; a clone under /tmp (CI's, often) is hidden by the
  # guest's tmpfs there, so the whole clone is shared instead
  if [ ${#rw_dirs[@]} -eq 0 ]; then
    mkdir -p "$here/build"
    case $(cd "$here" && pwd -P) in
      /tmp/*|/run/*|/dev/shm/*) rw_dirs=("$(cd "$here" && pwd -P)") ;;
      *) rw_dirs=("$(cd "$here/build" && pwd -P)") ;;
    esac
  fi
  for n in "${rw_dirs[@]}"; do guest_visible "$n" || return 2; done
  guest_visible "$(pwd -P)" && guest_visible "$(realpath "$script")" || return 2

  # What the guest reads: env (the exported environment and the job), shares, guest.
  {
    for n in $(compgen -e); do
      case $n in PWD|OLDPWD|SHLVL|_|TMPDIR|BASHOPTS|SHELLOPTS|BASH_*) continue ;; esac
      printf 'export %s=%q\n' "$n" "${!n}"
    done
    printf 'VCANRUN_CWD=%q\nVCANRUN_SCRIPT=%q\nVCANRUN_TIMEOUT=%q\nVCANRUN_NONCE=%q\n' \
      "$(pwd -P)" "$script" "$timeout_s" "$nonce"
    printf 'VCANRUN_ARGS=('; printf '%q ' "$@"; printf ')\n'
  } >"$job/env"
  i=0
  for n in "${rw_dirs[@]}"; do
    echo "rw$i $n" >>"$job/shares"
    shares+=(-fsdev "local,id=rw$i,path=$n,security_model=none,multidevs=remap"
             -device "virtio-9p-pci,fsdev=rw$i,mount_tag=rw$i")
    i=$((i + 1))
  done
  touch "$job/shares"
  echo "$here/tests/vm/guest.sh" >"$job/guest"
  mkfifo "$job/console"

  start=$(date +%s%N)
  console_filter "$start" "$nonce" <"$job/console" &
  local filter=$!
  # The guest kills SCRIPT at timeout_s; qemu itself gets grace_s more for boot and power-off.
  timeout -k 5 $((timeout_s + grace_s)) qemu-system-x86_64 -accel tcg -m 1024M -smp 2 \
    -nodefaults -no-user-config -display none -no-reboot \
    -kernel "$kernel" -initrd "$initrd" \
    -append "console=ttyS0 panic=-1 quiet loglevel=3 vcanrun_job=$job" \
    -chardev "file,id=console,path=$job/console" -serial chardev:console \
    -chardev stdio,id=out,signal=off -serial chardev:out \
    -fsdev "local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap" \
    -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot \
    -fsdev "local,id=job,path=$job,security_model=none" \
    -device virtio-9p-pci,fsdev=job,mount_tag=job \
    "${shares[@]}" </dev/null &
  local qemu=$!
  trap 'kill -TERM $qemu 2>/dev/null; say "interrupted"; exit 130' INT TERM
  wait $qemu; qrc=$?
  # A qemu that never opened the console leaves the filter blocked in open(): a read-write
  # open (which never blocks on a FIFO) releases it, and the close then gives it EOF.
  exec 8<>"$job/console"; exec 8>&-
  wait $filter
  elapsed=$(( ($(date +%s%N) - start) / 100000000 ))
  elapsed="$((elapsed / 10)).$((elapsed % 10))"
  rc=$(cat "$job/rc" 2>/dev/null)
  if [[ $rc =~ ^[0-9]+$ ]]; then
    [ $qrc = 0 ] || say "qemu exited with $qrc after the script had finished"
    say "qemu done in $elapsed s, script exit status $rc"
    return "$rc"
  fi
  if [ $qrc = 124 ] || [ $qrc = 137 ]; then
    say "qemu killed after $elapsed s (limit $((timeout_s + grace_s)) s): the guest hung"
  else
    say "the guest stopped after $elapsed s without the script's result (qemu status $qrc): panic, or a setup failure (console above)"
  fi
  return 125
}

# ---------------------------------------------------------------------------------------------

if [ "$mode" != qemu ]; then
  if native_setup; then
    trap native_cleanup EXIT
    run_native "$@"
    exit $?
  fi
  native_cleanup; native_vcan0=""; native_route=0
  [ "$mode" = native ] && { say "skip: $native_why"; exit 77; }
  say "$native_why: trying qemu"
fi
if ! qemu_prepare; then
  if [ "$mode" = qemu ]; then say "skip: $qemu_why"; else say "skip: $native_why; $qemu_why"; fi
  exit 77
fi
run_qemu "$@"
exit $?
