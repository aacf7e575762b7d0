#!/usr/bin/env bash
# The Debian package, checked without installing it (tests/packaging/CMakeLists.txt):
#   check_deb.sh DEB SOURCE_DIR BUILT_DAEMON
# File list and modes (dpkg-deb -c), control fields and conffiles (-I, -e),
# then, extracted into a temporary directory (-x): the unit's paths and
# systemd-analyze verify, rotahrsd --check-config on the packaged config, and
# a C client built from the extracted header, library and pkg-config file
# alone that reads the snapshot of the extracted daemon.
# Nothing touches the real root: everything lives under one mktemp -d.
set -euo pipefail
deb=$1 src=$2 built=$3
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
die() { echo "FAIL: $*" >&2; exit 1; }

[ -f "$deb" ] || die "$deb: no such package; build it first: cmake --build <build dir> --target package (scripts/test.sh does)"
[ "$deb" -nt "$built" ] || die "$deb is older than $built: rebuild it with cmake --build <build dir> --target package"

tmp=$(mktemp -d "${TMPDIR:-/tmp}/rotahrs-deb.XXXXXX")
daemon_pid=""
name="rotahrs-deb-test-$$"  # the snapshot segment of the daemon this test starts
cleanup() {
  if [ -n "$daemon_pid" ]; then kill -KILL "$daemon_pid" 2>/dev/null || true; fi
  rm -rf "$tmp"
  rm -f "/dev/shm/$name"  # the daemon leaves its segment (heartbeat 0) for readers to see it closed
}
trap cleanup EXIT

multiarch=$(dpkg-architecture -qDEB_HOST_MULTIARCH)
# ---- the file list ----
dpkg-deb -c "$deb" >"$tmp/contents.txt"
# "-rwxr-xr-x root/root 123 2026-12-16 22:30 ./usr/bin/rotahrs" -> "-rwxr-xr-x root/root ./usr/bin/rotahrs"
awk '{print $1, $2, $6}' "$tmp/contents.txt" >"$tmp/list.txt"
expect_file() {  # MODE PATH
  grep -qxF -- "$1 root/root .$2" "$tmp/list.txt" || fail "package: no $2 with mode $1 and owner root/root"
}
expect_file -rwxr-xr-x /usr/bin/rotahrs
expect_file -rwxr-xr-x /usr/sbin/rotahrsd
expect_file -rw-r--r-- /lib/systemd/system/rotahrsd.service
expect_file -rw-r--r-- /etc/rotahrs/rotahrsd.toml
for f in sim.toml hardware.toml.template cyclonedds-vehicle.xml.template cyclonedds-loopback.xml; do
  expect_file -rw-r--r-- "/usr/share/rotahrs/examples/$f"
done
# Every scenario of the source tree, by its name there.
n_scenarios=0
for f in "$src"/scenarios/*.toml; do
  expect_file -rw-r--r-- "/usr/share/rotahrs/scenarios/$(basename "$f")"
  n_scenarios=$((n_scenarios + 1))
done
[ "$n_scenarios" -gt 0 ] || fail "$src/scenarios: no scenario to look for"
for f in copyright changelog.gz README.md daemon.md snapshot-layout.md; do
  expect_file -rw-r--r-- "/usr/share/doc/rotahrs/$f"
done
for f in snapshot_reader.c snapshot_reader.py; do
  expect_file -rw-r--r-- "/usr/share/doc/rotahrs/examples/$f"
done
expect_file -rw-r--r-- /usr/share/man/man1/rotahrs.1.gz
expect_file -rw-r--r-- /usr/share/man/man8/rotahrsd.8.gz
expect_file -rw-r--r-- /usr/include/rotahrs/rotahrs_snapshot.h
expect_file -rw-r--r-- /usr/lib/$multiarch/librotahrs_snapshot.a
expect_file -rw-r--r-- /usr/lib/$multiarch/pkgconfig/rotahrs-snapshot.pc
# Nothing outside /etc, /lib/systemd and /usr, nothing in /usr/local.
bad=$(awk '{print $3}' "$tmp/list.txt" | grep -vE '^\./$|^\./(etc|lib|usr)/$|^\./etc/rotahrs/|^\./lib/systemd/|^\./usr/(bin|sbin|include|lib|share)/' || true)
[ -z "$bad" ] || fail "package: files outside the expected trees: $bad"
if grep -q '\./usr/local' "$tmp/list.txt"; then fail "package: files under /usr/local"; fi

# ---- control fields and conffiles ----
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = rotahrs ] || fail "Package: $(field Package), expected rotahrs"
[ "$(field Architecture)" = "$(dpkg --print-architecture)" ] || fail "Architecture: $(field Architecture)"
depends=$(field Depends)
# Package names alone, one a line: "libc6 (>= 2.35), adduser" -> libc6, adduser.
echo "$depends" | tr ',' '\n' | awk '{print $1}' >"$tmp/depends.txt"
for d in libc6 libstdc++6 libddsc0debian adduser init-system-helpers; do  # the libs: from dpkg-shlibdeps
  grep -qxF "$d" "$tmp/depends.txt" || fail "Depends: no $d in '$depends'"
done
dpkg-deb -I "$deb" >"$tmp/info.txt"
dpkg-deb -e "$deb" "$tmp/control"
# Every file the package puts in /etc is a conffile, and every conffile is in the package.
awk '{print $3}' "$tmp/list.txt" | grep '^\./etc/.*[^/]$' | sed 's/^\.//' | sort >"$tmp/etc-files.txt"
sort "$tmp/control/conffiles" >"$tmp/conffiles.txt"
diff -u "$tmp/etc-files.txt" "$tmp/conffiles.txt" >"$tmp/conffiles.diff" ||
  fail "conffiles differ from the files in /etc: $(cat "$tmp/conffiles.diff")"
for s in postinst prerm postrm; do
  [ -x "$tmp/control/$s" ] || { fail "control: no executable $s"; continue; }
  sh -n "$tmp/control/$s" || fail "control/$s: shell syntax error"
done

# ---- extracted ----
root=$tmp/root
dpkg-deb -x "$deb" "$root"
unit=$root/lib/systemd/system/rotahrsd.service
grep -qxF 'ExecStart=/usr/sbin/rotahrsd --config /etc/rotahrs/rotahrsd.toml' "$unit" ||
  fail "unit: ExecStart is not /usr/sbin/rotahrsd --config /etc/rotahrs/rotahrsd.toml: $(grep ExecStart= "$unit")"
grep -qxF 'ExecStartPre=/usr/sbin/rotahrsd --check-config /etc/rotahrs/rotahrsd.toml' "$unit" ||
  fail "unit: ExecStartPre: $(grep ExecStartPre= "$unit")"
if grep -v '^SystemCallFilter=' "$unit" | grep -qE '/usr/local|@[A-Z_]+@'; then
  fail "unit: a /usr/local path or an unfilled placeholder: $(grep -nE '/usr/local|@[A-Z_]+@' "$unit")"
fi
if [ -x /usr/bin/systemd-analyze ]; then
  # The packaged daemon is not in /usr/sbin here: point the unit's commands
  # at the extracted one (--root would lack the system's own units and /bin/kill).
  mkdir "$tmp/unit"
  sed "s|/usr/sbin/rotahrsd|$root/usr/sbin/rotahrsd|g" "$unit" >"$tmp/unit/rotahrsd.service"
  if ! /usr/bin/systemd-analyze verify "$tmp/unit/rotahrsd.service" >"$tmp/verify.txt" 2>&1 ||
    [ -s "$tmp/verify.txt" ]; then
    fail "systemd-analyze verify: $(cat "$tmp/verify.txt")"
  fi
else
  echo "note: systemd-analyze not installed: unit not verified"
fi

# The packaged configuration, checked by the packaged daemon.
grep -qx 'state_dir = ""' "$root/etc/rotahrs/rotahrsd.toml" ||
  fail "/etc/rotahrs/rotahrsd.toml: daemon.state_dir is not \"\" (systemd's StateDirectory)"
"$root/usr/sbin/rotahrsd" --check-config "$root/etc/rotahrs/rotahrsd.toml" >"$tmp/check.txt" 2>&1 ||
  fail "rotahrsd --check-config /etc/rotahrs/rotahrsd.toml: exit $?: $(cat "$tmp/check.txt")"

# The packaged tool finds the packaged scenarios (next to its own prefix,
# not the build machine's paths): a scenario only the extracted tree has.
cp "$root/usr/share/rotahrs/scenarios/error-free.toml" "$root/usr/share/rotahrs/scenarios/zz-package-probe.toml"
env -u ROTAHRS_SCENARIO_DIR "$root/usr/bin/rotahrs" scenarios >"$tmp/scenarios.txt" 2>&1 ||
  fail "rotahrs scenarios: exit $?: $(cat "$tmp/scenarios.txt")"
grep -q '^zz-package-probe ' "$tmp/scenarios.txt" ||
  fail "rotahrs scenarios does not read $root/usr/share/rotahrs/scenarios: $(cat "$tmp/scenarios.txt")"

# ---- a local consumer: header + library + pkg-config file from the package only ----
export PKG_CONFIG_PATH=$root/usr/lib/$multiarch/pkgconfig
export PKG_CONFIG_LIBDIR=$root/usr/lib/$multiarch/pkgconfig  # nothing from the machine's own .pc files
grep -qx 'prefix=/usr' "$PKG_CONFIG_PATH/rotahrs-snapshot.pc" || fail "rotahrs-snapshot.pc: prefix is not /usr"
flags=$(pkg-config --define-variable=prefix="$root/usr" --cflags --libs rotahrs-snapshot) ||
  die "pkg-config rotahrs-snapshot failed"
case "$flags" in
  *"-I$root/usr/include"*"-L$root/usr/lib/$multiarch"*) ;;
  *) fail "pkg-config: flags do not point into the extracted tree: $flags" ;;
esac
# shellcheck disable=SC2086
cc -std=c11 -Wall -Wextra -Werror -o "$tmp/client" "$src/tests/packaging/snapshot_client.c" $flags ||
  die "the C client does not build against the package: cc ... $flags"
# The shipped example, as its comment says to build it.
# shellcheck disable=SC2086
cc -std=c11 -Wall -Wextra -Werror -o "$tmp/example" "$root/usr/share/doc/rotahrs/examples/snapshot_reader.c" $flags ||
  die "the packaged example does not build against the package: cc ... $flags"

"$tmp/client" "$name" 1 >"$tmp/client0.txt" && fail "client: a snapshot '$name' before any daemon ran"
# The packaged daemon on the simulated rig, writing the segment the client reads.
mkdir -p "$tmp/state"
sed -e "s|^state_dir = \"\"|state_dir = \"$tmp/state\"|" -e 's/^lock_memory = true/lock_memory = false/' \
  -e 's/^priority = [0-9]*/priority = 0/' "$root/etc/rotahrs/rotahrsd.toml" >"$tmp/run.toml"
printf '\n[outputs]\nshm_name = "%s"\ndds_enabled = false\n' "$name" >>"$tmp/run.toml"
"$root/usr/sbin/rotahrsd" --config "$tmp/run.toml" >"$tmp/daemon.txt" 2>&1 &
daemon_pid=$!
if "$tmp/client" "$name" 300 >"$tmp/client1.txt"; then
  grep -qx "ok writer_pid=$daemon_pid output_count=[1-9][0-9]* layout_version=[0-9]* source=.*" "$tmp/client1.txt" ||
    fail "client: the snapshot is not the packaged daemon's (pid $daemon_pid): $(cat "$tmp/client1.txt")"
  # The packaged configuration is the simulated rig, and its outputs say so (docs/packaging.md).
  grep -q " source=sim$" "$tmp/client1.txt" || fail "client: the packaged config's snapshot is not marked sim: $(cat "$tmp/client1.txt")"
  "$tmp/example" "$name" "$(id -un)" >"$tmp/example.txt" ||
    fail "the packaged example reader: $(cat "$tmp/example.txt")"
else
  fail "client: no snapshot from the packaged daemon: $(cat "$tmp/client1.txt"); daemon: $(tail -5 "$tmp/daemon.txt")"
fi
kill -TERM "$daemon_pid"
rc=0
wait "$daemon_pid" || rc=$?
daemon_pid=""
[ "$rc" -eq 0 ] || fail "the packaged daemon exited $rc on SIGTERM: $(tail -5 "$tmp/daemon.txt")"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed; package contents:" >&2
  cat "$tmp/contents.txt" >&2
  exit 1
fi
echo "package OK: $(wc -l <"$tmp/list.txt") entries, $n_scenarios scenarios, client: $(cat "$tmp/client1.txt")"
