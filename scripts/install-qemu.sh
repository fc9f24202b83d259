#!/usr/bin/env bash
# Installs Debian's qemu-system-arm (7.2, which runs mps2-an386 well) into .tools/qemu
# without touching the system: `apt-get download` and `dpkg -x` of the package and of the
# libraries a fresh machine lacks. Prints the wrapper's path. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD/.tools/qemu"
wrapper="$PWD/.tools/qemu-system-arm"
if [ -x "$wrapper" ] && "$wrapper" -M help 2>/dev/null | grep -q mps2-an386; then
  echo "$wrapper"
  exit 0
fi
mkdir -p "$root" .tools/debs
(
  cd .tools/debs
  apt-get update -qq >/dev/null 2>&1 || true
  apt-get download qemu-system-arm libfdt1 libcapstone4 libpmem1 librdmacm1 libibverbs1 \
    libslirp0 libvdeplug2 libndctl6 libdaxctl1 libnl-3-200 libnl-route-3-200 >/dev/null
  for d in *.deb; do dpkg -x "$d" "$root"; done
)
cat > "$wrapper" <<WRAP
#!/usr/bin/env bash
export LD_LIBRARY_PATH="$root/usr/lib/x86_64-linux-gnu:$root/lib/x86_64-linux-gnu\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
exec "$root/usr/bin/qemu-system-arm" "\$@"
WRAP
chmod +x "$wrapper"
"$wrapper" -M help | grep -q mps2-an386
echo "$wrapper"
