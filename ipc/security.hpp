#pragma once
// DDS Security (OMG DDS-Security 1.1, Cyclone's builtin PKI-DH, access
// control and AES-GCM plugins) for rotahrs: creating the CAs, identities,
// governance and permissions with the OpenSSL C API, checking them, and the
// Cyclone configuration that uses them. docs/security.md explains the choices
// and the threat model.
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rotahrs::ipc::security {

struct SecurityError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a participant may do on the rotahrs topics (permissions document).
enum class Role { kDaemon, kReader, kCommander };
const char* to_string(Role role);
Role role_from_string(std::string_view name);  // throws SecurityError naming the accepted ones

struct Identity {
  std::string name;  // file prefix and certificate CN
  Role role = Role::kReader;
};

struct InitOptions {
  std::filesystem::path dir;
  // The daemon is always created; these are the clients.
  std::vector<Identity> clients = {{"reader", Role::kReader}, {"commander", Role::kCommander}};
  int valid_days = 3650;
  std::string ros_imu_topic = "/rotahrs/imu";  // granted under its DDS name (rt/...)
  // Cyclone XML whose network settings the NAME.xml files take (empty: the
  // loopback-only config/cyclonedds-loopback.xml); e.g. the vehicle's.
  std::filesystem::path network_config;
};

// Creates DIR (0700) and in it: identity_ca.pem/_key.pem, permissions_ca.pem/
// _key.pem, governance.xml/.p7s and, per identity NAME (the daemon first),
// NAME_cert.pem, NAME_key.pem, NAME_permissions.xml/.p7s and NAME.xml, a
// loopback-only Cyclone configuration for that identity. Keys are 0600.
// Refuses a DIR that already holds identity_ca.pem (never overwrites a CA).
void init(const InitOptions& options);

// Issues NAME_cert.pem / NAME_key.pem again from DIR's identity CA, valid over
// [not_before, not_after] (tests make expired and not-yet-valid ones with it).
void reissue_identity(const std::filesystem::path& dir, const std::string& name, std::time_t not_before,
                      std::time_t not_after);

// The files one participant uses (Cyclone's Security element).
struct ParticipantFiles {
  std::filesystem::path identity_ca, identity_certificate, private_key, permissions_ca, governance, permissions;
};
ParticipantFiles files_of(const std::filesystem::path& dir, const std::string& name);

// Every problem with those files at time `now`, each naming the file and the
// reason (chain, signature, expiry with its date, key mode and match); empty =
// usable.
std::vector<std::string> check_participant(const ParticipantFiles& files, std::time_t now);
// check_participant for every NAME_cert.pem in DIR; also the CAs' own dates.
std::vector<std::string> check_dir(const std::filesystem::path& dir, std::time_t now);

// The files a Cyclone XML configuration's Security element names (file: URIs),
// or nullopt-like empty `found` when it has none.
struct ConfiguredSecurity {
  bool found = false;
  ParticipantFiles files;
  bool shared_memory_enabled = false;  // <SharedMemory><Enable>true: bypasses the plugins
  // The id of the <Domain> element the Security element is in ("any" when
  // it has none): Cyclone applies that section to that domain only.
  std::string domain_id = "any";
};
ConfiguredSecurity parse_cyclone_config(std::string_view xml);
// The configuration text CYCLONEDDS_URI names (file://, a path or inline XML);
// empty when unset. Throws SecurityError when the file cannot be read.
std::string cyclone_config_from_env();
// Before creating a participant on domain_id (-1: the configuration's own):
// throws SecurityError listing every problem of a configuration that enables
// security, enables shared memory with it, or enables it for another domain
// than the one created (which would then run with no security at all).
void preflight(std::string_view cyclone_xml, std::time_t now, long domain_id = -1);

// config/cyclonedds-loopback.xml, every domain instance of the process on
// wire domain external_domain_id (ExternalDomainId) when >= 0: the plain
// (insecure) counterpart of cyclone_config below.
std::string loopback_config(int external_domain_id = -1);

// A Cyclone configuration for identity NAME of DIR: the loopback-only network
// settings of config/cyclonedds-loopback.xml, shared memory off, and the
// Security element. external_domain_id >= 0 puts every domain instance of a
// process on that wire domain (tests run several identities in one process).
std::string cyclone_config(const std::filesystem::path& dir, const std::string& name, int external_domain_id = -1);
// The same with the network settings of `network_xml` (a Cyclone XML with one Domain).
std::string cyclone_config(const std::filesystem::path& dir, const std::string& name, const std::string& network_xml,
                           int external_domain_id);

// The directory Cyclone's security plugins are loaded from (build-time default).
std::string plugin_dir();

}  // namespace rotahrs::ipc::security
