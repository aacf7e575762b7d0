#include "ipc/security.hpp"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "ipc/topics.hpp"

#ifndef ROTAHRS_DDS_SECURITY_PLUGIN_DIR
#error "the build must say where Cyclone's security plugins are (ipc/CMakeLists.txt)"
#endif
#ifndef ROTAHRS_LOOPBACK_CONFIG
#error "the build must give the loopback configuration (ipc/CMakeLists.txt)"
#endif

namespace rotahrs::ipc::security {
namespace fs = std::filesystem;
namespace {

// OpenSSL objects own C resources: one deleter each, so every early throw frees them.
template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Pkey = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Ext = std::unique_ptr<X509_EXTENSION, Deleter<X509_EXTENSION, X509_EXTENSION_free>>;

constexpr mode_t kKeyMode = 0600;
constexpr std::time_t kDay = 86400;

// The oldest OpenSSL error, for messages (the queue is cleared).
std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "unknown OpenSSL error";
  std::array<char, 256> buf{};
  ERR_error_string_n(e, buf.data(), buf.size());
  return buf.data();
}

[[noreturn]] void fail(const std::string& what) {
  throw SecurityError(std::string(what).append(": ").append(openssl_error()));
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SecurityError(path.string().append(": cannot read: ").append(std::strerror(errno)));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Mode set explicitly (fchmod), whatever the umask; O_NOFOLLOW: never through a planted link.
void write_text(const fs::path& path, std::string_view text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) throw SecurityError(path.string().append(": cannot create: ").append(std::strerror(errno)));
  bool ok = ::fchmod(fd, mode) == 0;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  const int saved = errno;
  if (::close(fd) != 0 && ok) ok = false;
  if (!ok) throw SecurityError(path.string().append(": cannot write: ").append(std::strerror(saved)));
}

std::string bio_text(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Cert load_cert(const fs::path& path) {
  const std::string pem = read_text(path);
  Bio bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(path.string().append(": not a PEM certificate"));
  return cert;
}

Pkey load_key(const fs::path& path) {
  const std::string pem = read_text(path);
  Bio bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  Pkey key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  if (!key) fail(path.string().append(": not an unencrypted PEM private key"));
  return key;
}

std::string utc_text(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf.data();
}

// The permissions document's date form (DDS-Security 9.4.1.3, UTC).
std::string xml_date(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%S", &tm);
  return buf.data();
}

// xml_date's form back to a time; nullopt if it is not that form.
std::optional<std::time_t> parse_xml_date(const std::string& text) {
  std::tm tm{};
  const char* end = strptime(text.c_str(), "%Y-%m-%dT%H:%M:%S", &tm);
  if (end == nullptr || *end != '\0') return std::nullopt;
  return timegm(&tm);
}

std::time_t asn1_time(const ASN1_TIME* t) {
  std::tm tm{};
  if (ASN1_TIME_to_tm(t, &tm) != 1) return 0;
  return timegm(&tm);
}

std::string common_name(X509* cert) {
  std::array<char, 256> cn{};
  if (X509_NAME_get_text_by_NID(X509_get_subject_name(cert), NID_commonName, cn.data(), cn.size()) < 0) return {};
  return cn.data();
}

// ECDSA P-256: Cyclone's PKI-DH takes it (and RSA-2048); smaller and faster to handshake.
Pkey new_key() {
  Pkey key(EVP_EC_gen("P-256"));
  if (!key) fail("generating a P-256 key");
  return key;
}

void add_ext(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  Ext ext(X509V3_EXT_conf_nid(nullptr, &ctx, nid, value));
  if (!ext || X509_add_ext(cert, ext.get(), -1) != 1) fail(std::string("certificate extension ").append(value));
}

// issuer == nullptr: self-signed (a CA).
Cert new_cert(EVP_PKEY* key, const std::string& cn, X509* issuer, EVP_PKEY* issuer_key, bool is_ca,
              std::time_t not_before, std::time_t not_after) {
  Cert cert(X509_new());
  if (!cert) fail("X509_new");
  std::uint64_t serial = 0;
  if (RAND_bytes(reinterpret_cast<unsigned char*>(&serial), sizeof serial) != 1) fail("random serial");
  serial >>= 1;  // positive
  X509_set_version(cert.get(), 2);
  ASN1_INTEGER_set_uint64(X509_get_serialNumber(cert.get()), serial);
  if (ASN1_TIME_set(X509_getm_notBefore(cert.get()), not_before) == nullptr ||
      ASN1_TIME_set(X509_getm_notAfter(cert.get()), not_after) == nullptr)
    fail("certificate dates");
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(cert.get(), issuer != nullptr ? X509_get_subject_name(issuer) : name);
  X509_set_pubkey(cert.get(), key);
  X509* signer = issuer != nullptr ? issuer : cert.get();
  add_ext(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (is_ca) {
    add_ext(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature as well: the permissions CA signs the S/MIME documents itself.
    add_ext(cert.get(), signer, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    add_ext(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  if (X509_sign(cert.get(), issuer_key != nullptr ? issuer_key : key, EVP_sha256()) == 0) fail("signing " + cn);
  return cert;
}

void write_cert(const fs::path& path, X509* cert) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (PEM_write_bio_X509(bio.get(), cert) != 1) fail(path.string());
  write_text(path, bio_text(bio.get()), 0644);
}

void write_key(const fs::path& path, EVP_PKEY* key) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1) fail(path.string());
  write_text(path, bio_text(bio.get()), kKeyMode);
}

// S/MIME, clear-signed with the text/plain header: what `openssl smime -sign
// -text` writes and Cyclone's access control verifies (PKCS7_verify, PKCS7_TEXT).
std::string smime_sign(const std::string& document, X509* cert, EVP_PKEY* key) {
  constexpr int kFlags = PKCS7_DETACHED | PKCS7_STREAM | PKCS7_TEXT;
  Bio in(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  Pkcs7 p7(PKCS7_sign(cert, key, nullptr, in.get(), kFlags));
  if (!p7) fail("S/MIME signing");
  Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), in.get(), kFlags) != 1) fail("S/MIME writing");
  return bio_text(out.get());
}

// The names of the topics one kind of writer writes (ipc/topics.hpp).
std::vector<std::string> topics_written_by(TopicWriter writer, const std::string& ros_imu_topic) {
  std::vector<std::string> names;
  for (const TopicSpec& t : kTopics)
    if (t.writer == writer) names.push_back(topic_dds_name(t.topic, ros_imu_topic));
  return names;
}

std::string topics_xml(const std::vector<std::string>& topics) {
  std::string s = "<topics>";
  for (const auto& t : topics) s.append("<topic>").append(t).append("</topic>");
  return s.append("</topics>");
}

// What each role may publish and subscribe (docs/security.md, "Roles").
std::string permissions_xml(const std::string& cn, Role role, const std::string& ros_imu_topic, std::time_t not_before,
                            std::time_t not_after) {
  const std::vector<std::string> outputs = topics_written_by(TopicWriter::kDaemonOutput, ros_imu_topic);
  const std::vector<std::string> replies = topics_written_by(TopicWriter::kDaemonReply, ros_imu_topic);
  const std::vector<std::string> commands = topics_written_by(TopicWriter::kCommander, ros_imu_topic);
  const auto both = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  std::vector<std::string> publish, subscribe;
  switch (role) {
    case Role::kDaemon:
      publish = both(outputs, replies);
      subscribe = commands;
      break;
    case Role::kReader:
      subscribe = outputs;
      break;
    case Role::kCommander:
      subscribe = both(outputs, replies);
      publish = commands;
      break;
  }
  std::string rule =
      "      <allow_rule>\n"
      "        <domains><id_range><min>0</min><max>230</max></id_range></domains>\n";
  if (!publish.empty()) rule.append("        <publish>").append(topics_xml(publish)).append("</publish>\n");
  if (!subscribe.empty()) rule.append("        <subscribe>").append(topics_xml(subscribe)).append("</subscribe>\n");
  rule.append("      </allow_rule>\n");
  return std::string(
             "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
             "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
             "omg_shared_ca_permissions.xsd\">\n"
             "  <permissions>\n"
             "    <grant name=\"rotahrs_")
      .append(cn)
      .append("\">\n      <subject_name>CN=")
      .append(cn)
      .append("</subject_name>\n      <validity><not_before>")
      .append(xml_date(not_before))
      .append("</not_before><not_after>")
      .append(xml_date(not_after))
      .append("</not_after></validity>\n")
      .append(rule)
      .append(
          "      <default>DENY</default>\n"
          "    </grant>\n"
          "  </permissions>\n"
          "</dds>\n");
}

std::string topic_rule(const char* expression, const char* protection) {
  return std::string("        <topic_rule>\n          <topic_expression>")
      .append(expression)
      .append(
          "</topic_expression>\n"
          "          <enable_discovery_protection>true</enable_discovery_protection>\n"
          "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
          "          <enable_read_access_control>true</enable_read_access_control>\n"
          "          <enable_write_access_control>true</enable_write_access_control>\n"
          "          <metadata_protection_kind>")
      .append(protection)
      .append("</metadata_protection_kind>\n          <data_protection_kind>")
      .append(protection)
      .append("</data_protection_kind>\n        </topic_rule>\n");
}

// Domains 0..230: the most Cyclone's access control parser accepts.
// Commands and replies encrypted (who commands what is nobody else's
// business, and a replayed or altered command must not pass); the outputs
// signed only: integrity is the safety property, the attitude is no secret,
// and signing costs less than encrypting at 50-200 Hz (docs/security.md).
std::string governance_xml() {
  return std::string(
             "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
             "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
             "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
             "omg_shared_ca_governance.xsd\">\n"
             "  <domain_access_rules>\n"
             "    <domain_rule>\n"
             "      <domains><id_range><min>0</min><max>230</max></id_range></domains>\n"
             "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
             "      <enable_join_access_control>true</enable_join_access_control>\n"
             "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
             "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
             "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
             "      <topic_access_rules>\n")
      .append(topic_rule("rotahrs/command*", "ENCRYPT"))
      .append(topic_rule("*", "SIGN"))
      .append(
          "      </topic_access_rules>\n"
          "    </domain_rule>\n"
          "  </domain_access_rules>\n"
          "</dds>\n");
}

struct Ca {
  Cert cert;
  Pkey key;
};

Ca load_ca(const fs::path& dir, const char* name) {
  return {load_cert(dir / (std::string(name) + ".pem")), load_key(dir / (std::string(name) + "_key.pem"))};
}

void issue(const fs::path& dir, const std::string& name, const Ca& ca, std::time_t not_before, std::time_t not_after) {
  Pkey key = new_key();
  Cert cert = new_cert(key.get(), name, ca.cert.get(), ca.key.get(), false, not_before, not_after);
  write_key(dir / (name + "_key.pem"), key.get());
  write_cert(dir / (name + "_cert.pem"), cert.get());
}

void check_name(const std::string& name) {
  if (name.empty() || name.size() > 64 ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
    throw SecurityError("identity name '" + name + "': use 1..64 of a-z, 0-9, '_', '-'");
  // Their files are the CAs' and the governance's: a client by that name would overwrite them.
  for (const char* reserved : {"identity_ca", "permissions_ca", "governance"})
    if (name == reserved) throw SecurityError("identity name '" + name + "' is reserved (the CA and governance files)");
}

// Text of the first <tag>...</tag> inside `xml`, trimmed; empty when absent.
std::string element(std::string_view xml, const std::string& tag) {
  const std::string open = "<" + tag + ">";
  const std::size_t a = xml.find(open);
  if (a == std::string_view::npos) return {};
  const std::size_t b = xml.find("</" + tag + ">", a);
  if (b == std::string_view::npos) return {};
  std::string_view v = xml.substr(a + open.size(), b - a - open.size());
  const std::size_t first = v.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  v = v.substr(first, v.find_last_not_of(" \t\r\n") - first + 1);
  return std::string(v);
}

fs::path file_uri(const std::string& uri) {
  if (uri.rfind("file://", 0) == 0) return uri.substr(7);
  if (uri.rfind("file:", 0) == 0) return uri.substr(5);
  return uri;
}

// A validity window, a certificate's or a grant's: "WHAT expired on DATE".
void check_window(const fs::path& path, const char* what, std::time_t not_before, std::time_t not_after,
                  std::time_t now, std::vector<std::string>& problems) {
  if (now > not_after)
    problems.push_back(path.string().append(": ").append(what).append(" expired on ").append(utc_text(not_after)));
  if (now < not_before)
    problems.push_back(
        path.string().append(": ").append(what).append(" not valid before ").append(utc_text(not_before)));
}

void check_dates(const fs::path& path, X509* cert, std::time_t now, std::vector<std::string>& problems) {
  check_window(path, "certificate", asn1_time(X509_get0_notBefore(cert)), asn1_time(X509_get0_notAfter(cert)), now,
               problems);
}

void check_key_file(const fs::path& path, std::vector<std::string>& problems) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    problems.push_back(path.string().append(": ").append(std::strerror(errno)));
    return;
  }
  if (!S_ISREG(st.st_mode)) {
    problems.push_back(path.string().append(": private key is not a regular file"));
    return;
  }
  if ((st.st_mode & 077) != 0) {
    std::array<char, 8> mode{};
    std::snprintf(mode.data(), mode.size(), "%04o", static_cast<unsigned>(st.st_mode & 07777));
    problems.push_back(path.string()
                           .append(": private key has mode ")
                           .append(mode.data())
                           .append(", must be 0600 (chmod 600 ")
                           .append(path.string())
                           .append(")"));
  }
  if (st.st_uid != ::geteuid())
    problems.push_back(path.string()
                           .append(": private key owned by uid ")
                           .append(std::to_string(st.st_uid))
                           .append(", not by this user"));
}

// Signature of an S/MIME document by the permissions CA; returns the signed content.
std::string verify_smime(const fs::path& path, X509* permissions_ca, const fs::path& ca_path,
                         std::vector<std::string>& problems) {
  std::string text;
  try {
    text = read_text(path);
  } catch (const SecurityError& e) {
    problems.emplace_back(e.what());
    return {};
  }
  Bio bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) {
    problems.push_back(path.string().append(": not an S/MIME signed document (").append(openssl_error()).append(")"));
    return {};
  }
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), permissions_ca);
  X509_STORE_set_flags(store.get(), X509_V_FLAG_NO_CHECK_TIME);  // dates are reported on their own
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    problems.push_back(path.string()
                           .append(": signature does not verify against ")
                           .append(ca_path.string())
                           .append(" (modified, unsigned or signed by another CA: ")
                           .append(openssl_error())
                           .append(")"));
    return {};
  }
  return bio_text(out.get());
}

}  // namespace

const char* to_string(Role role) {
  switch (role) {
    case Role::kDaemon:
      return "daemon";
    case Role::kReader:
      return "reader";
    case Role::kCommander:
      return "commander";
  }
  return "unknown";
}

Role role_from_string(std::string_view name) {
  for (const Role r : {Role::kDaemon, Role::kReader, Role::kCommander})
    if (name == to_string(r)) return r;
  throw SecurityError(std::string("role '").append(name).append("': must be daemon, reader or commander"));
}

std::string plugin_dir() { return ROTAHRS_DDS_SECURITY_PLUGIN_DIR; }

ParticipantFiles files_of(const fs::path& dir, const std::string& name) {
  return {dir / "identity_ca.pem",    dir / (name + "_cert.pem"), dir / (name + "_key.pem"),
          dir / "permissions_ca.pem", dir / "governance.p7s",     dir / (name + "_permissions.p7s")};
}

namespace {
// network_xml with ExternalDomainId set (external_domain_id >= 0).
std::string with_external_domain(std::string xml, int external_domain_id) {
  const std::size_t end = xml.rfind("</Domain>");
  if (end == std::string::npos) throw SecurityError("network configuration has no <Domain> element");
  if (external_domain_id < 0) return xml;
  const std::string ext =
      std::string("<ExternalDomainId>").append(std::to_string(external_domain_id)).append("</ExternalDomainId>");
  const std::size_t d = xml.rfind("</Discovery>");
  if (d != std::string::npos)
    xml.insert(d, ext);
  else
    xml.insert(end, "    <Discovery>" + ext + "</Discovery>\n");
  return xml;
}
}  // namespace

std::string loopback_config(int external_domain_id) {
  return with_external_domain(read_text(ROTAHRS_LOOPBACK_CONFIG), external_domain_id);
}

std::string cyclone_config(const fs::path& dir, const std::string& name, int external_domain_id) {
  return cyclone_config(dir, name, read_text(ROTAHRS_LOOPBACK_CONFIG), external_domain_id);
}

std::string cyclone_config(const fs::path& dir_in, const std::string& name, const std::string& network_xml,
                           int external_domain_id) {
  const fs::path dir = fs::absolute(dir_in);
  const ParticipantFiles f = files_of(dir, name);
  const std::string plugins = plugin_dir();
  const auto library = [&](const char* lib, const char* what) {
    return std::string("<Library path=\"")
        .append(plugins)
        .append("/libdds_security_")
        .append(lib)
        .append(".so\" initFunction=\"init_")
        .append(what)
        .append("\" finalizeFunction=\"finalize_")
        .append(what)
        .append("\"/>");
  };
  const auto uri = [](const fs::path& p) { return std::string("file:").append(p.string()); };
  std::string security =
      std::string("    <!-- rotahrs security init: identity ")
          .append(name)
          .append(
              ". Shared memory stays off: delivery through it would bypass the security plugins. -->\n"
              "    <SharedMemory><Enable>false</Enable></SharedMemory>\n"
              "    <Security>\n      <Authentication>\n        ")
          .append(library("auth", "authentication"))
          .append("\n        <IdentityCertificate>")
          .append(uri(f.identity_certificate))
          .append("</IdentityCertificate>\n        <PrivateKey>")
          .append(uri(f.private_key))
          .append("</PrivateKey>\n        <IdentityCA>")
          .append(uri(f.identity_ca))
          .append("</IdentityCA>\n      </Authentication>\n      <AccessControl>\n        ")
          .append(library("ac", "access_control"))
          .append("\n        <PermissionsCA>")
          .append(uri(f.permissions_ca))
          .append("</PermissionsCA>\n        <Governance>")
          .append(uri(f.governance))
          .append("</Governance>\n        <Permissions>")
          .append(uri(f.permissions))
          .append("</Permissions>\n      </AccessControl>\n      <Cryptographic>\n        ")
          .append(library("crypto", "crypto"))
          .append("\n      </Cryptographic>\n    </Security>\n");
  std::string xml = with_external_domain(network_xml, external_domain_id);
  const std::size_t end = xml.rfind("</Domain>");
  if (xml.find("<Security>") != std::string::npos || xml.find("<SharedMemory>") != std::string::npos)
    throw SecurityError("network configuration already has a Security or SharedMemory element");
  xml.insert(end, security);
  return xml;
}

void init(const InitOptions& o) {
  for (std::size_t i = 0; i < o.clients.size(); ++i) {
    check_name(o.clients[i].name);
    if (o.clients[i].name == "daemon") throw SecurityError("client name 'daemon' is the daemon's own identity");
    for (std::size_t j = 0; j < i; ++j)
      if (o.clients[j].name == o.clients[i].name)
        throw SecurityError("client name '" + o.clients[i].name + "' given twice");
  }
  if (o.valid_days < 1) throw SecurityError("validity must be at least 1 day");
  try {
    ros_topic_to_dds(o.ros_imu_topic);
  } catch (const std::invalid_argument& e) {
    throw SecurityError(e.what());
  }
  const fs::path& dir = o.dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw SecurityError(dir.string().append(": cannot create: ").append(ec.message()));
  if (fs::exists(dir / "identity_ca.pem"))
    throw SecurityError(
        (dir / "identity_ca.pem").string().append(" exists: refusing to replace a CA (use another DIR)"));
  // Private keys go in here: only the owner may list it.
  fs::permissions(dir, fs::perms::owner_all, ec);
  if (ec) throw SecurityError(dir.string().append(": cannot set mode 0700: ").append(ec.message()));
  const std::string network_xml =
      read_text(o.network_config.empty() ? fs::path(ROTAHRS_LOOPBACK_CONFIG) : o.network_config);

  const std::time_t now = std::time(nullptr);
  const std::time_t not_before = now - 3600;  // tolerates clocks a little behind
  const std::time_t not_after = now + o.valid_days * kDay;
  Ca cas[2];
  const char* ca_names[2] = {"identity_ca", "permissions_ca"};
  for (int i = 0; i < 2; ++i) {
    cas[i].key = new_key();
    cas[i].cert = new_cert(cas[i].key.get(), std::string("rotahrs ").append(ca_names[i]), nullptr, nullptr, true,
                           not_before, not_after);
    write_key(dir / (std::string(ca_names[i]) + "_key.pem"), cas[i].key.get());
    write_cert(dir / (std::string(ca_names[i]) + ".pem"), cas[i].cert.get());
  }
  const Ca& permissions_ca = cas[1];
  const std::string governance = governance_xml();
  write_text(dir / "governance.xml", governance, 0644);
  write_text(dir / "governance.p7s", smime_sign(governance, permissions_ca.cert.get(), permissions_ca.key.get()), 0644);

  std::vector<Identity> identities = {{"daemon", Role::kDaemon}};
  identities.insert(identities.end(), o.clients.begin(), o.clients.end());
  for (const Identity& id : identities) {
    issue(dir, id.name, cas[0], not_before, not_after);
    const std::string perms = permissions_xml(id.name, id.role, o.ros_imu_topic, not_before, not_after);
    write_text(dir / (id.name + "_permissions.xml"), perms, 0644);
    write_text(dir / (id.name + "_permissions.p7s"),
               smime_sign(perms, permissions_ca.cert.get(), permissions_ca.key.get()), 0644);
    write_text(dir / (id.name + ".xml"), cyclone_config(dir, id.name, network_xml, -1), 0644);
  }
}

void reissue_identity(const fs::path& dir, const std::string& name, std::time_t not_before, std::time_t not_after) {
  check_name(name);
  issue(dir, name, load_ca(dir, "identity_ca"), not_before, not_after);
}

namespace {
// The grant's own validity (DDS-Security 9.4.1.3): Cyclone refuses a
// participant outside it, whatever its certificate says.
void check_grant_dates(const fs::path& path, const std::string& perms, std::time_t now,
                       std::vector<std::string>& problems) {
  const std::string from_text = element(perms, "not_before"), to_text = element(perms, "not_after");
  const std::optional<std::time_t> from = parse_xml_date(from_text), to = parse_xml_date(to_text);
  if (!from || !to) {
    problems.push_back(path.string()
                           .append(": grant validity not in the form YYYY-MM-DDThh:mm:ss (not_before '")
                           .append(from_text)
                           .append("', not_after '")
                           .append(to_text)
                           .append("')"));
    return;
  }
  check_window(path, "grant", *from, *to, now, problems);
}
}  // namespace

std::vector<std::string> check_participant(const ParticipantFiles& f, std::time_t now) {
  std::vector<std::string> problems;
  const auto load = [&](const fs::path& p) -> Cert {
    try {
      return load_cert(p);
    } catch (const SecurityError& e) {
      problems.emplace_back(e.what());
      return nullptr;
    }
  };
  Cert identity_ca = load(f.identity_ca);
  Cert permissions_ca = load(f.permissions_ca);
  Cert cert = load(f.identity_certificate);
  if (identity_ca) check_dates(f.identity_ca, identity_ca.get(), now, problems);
  if (permissions_ca) check_dates(f.permissions_ca, permissions_ca.get(), now, problems);
  if (cert) {
    check_dates(f.identity_certificate, cert.get(), now, problems);
    if (identity_ca) {
      Store store(X509_STORE_new());
      X509_STORE_add_cert(store.get(), identity_ca.get());
      X509_STORE_set_flags(store.get(), X509_V_FLAG_NO_CHECK_TIME);
      StoreCtx ctx(X509_STORE_CTX_new());
      X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
      if (X509_verify_cert(ctx.get()) != 1) {
        problems.push_back(f.identity_certificate.string()
                               .append(": not issued by ")
                               .append(f.identity_ca.string())
                               .append(" (")
                               .append(X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())))
                               .append(")"));
      }
    }
  }
  check_key_file(f.private_key, problems);
  try {
    Pkey key = load_key(f.private_key);
    if (cert && X509_check_private_key(cert.get(), key.get()) != 1)
      problems.push_back(
          f.private_key.string().append(": does not belong to ").append(f.identity_certificate.string()));
  } catch (const SecurityError& e) {
    problems.emplace_back(e.what());
  }
  ERR_clear_error();
  if (permissions_ca) {
    verify_smime(f.governance, permissions_ca.get(), f.permissions_ca, problems);
    const std::string perms = verify_smime(f.permissions, permissions_ca.get(), f.permissions_ca, problems);
    if (cert && !perms.empty()) {
      const std::string subject = "CN=" + common_name(cert.get());
      if (element(perms, "subject_name") != subject)
        problems.push_back(f.permissions.string()
                               .append(": grants '")
                               .append(element(perms, "subject_name"))
                               .append("', not this identity's '")
                               .append(subject)
                               .append("'"));
    }
    if (!perms.empty()) check_grant_dates(f.permissions, perms, now, problems);
  }
  return problems;
}

std::vector<std::string> check_dir(const fs::path& dir, std::time_t now) {
  std::vector<std::string> problems;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return {dir.string().append(": not a directory")};
  for (const char* ca : {"identity_ca_key.pem", "permissions_ca_key.pem"})
    if (fs::exists(dir / ca, ec)) check_key_file(dir / ca, problems);
  bool any = false;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string file = entry.path().filename().string();
    const std::string suffix = "_cert.pem";
    if (file.size() <= suffix.size() || file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    any = true;
    for (auto& p : check_participant(files_of(dir, file.substr(0, file.size() - suffix.size())), now))
      problems.push_back(std::move(p));
  }
  if (!any) problems.push_back(dir.string().append(": no identity (NAME_cert.pem) in it"));
  std::sort(problems.begin(), problems.end());
  problems.erase(std::unique(problems.begin(), problems.end()), problems.end());
  return problems;
}

ConfiguredSecurity parse_cyclone_config(std::string_view xml) {
  ConfiguredSecurity c;
  const std::size_t a = xml.find("<Security>");
  const std::size_t shm = xml.find("<SharedMemory>");
  if (shm != std::string_view::npos) {
    const std::string enable = element(xml.substr(shm), "Enable");
    c.shared_memory_enabled = enable == "true";
  }
  if (a == std::string_view::npos) return c;
  const std::string_view s = xml.substr(a);
  c.found = true;
  // "<Domain " only: <DomainId> and friends are other elements; "<Domain>" has no id (any).
  const std::string_view before = xml.substr(0, a);
  const std::size_t domain = before.rfind("<Domain "), bare = before.rfind("<Domain>");
  if (domain != std::string_view::npos && (bare == std::string_view::npos || domain > bare)) {
    const std::string_view tag = xml.substr(domain, xml.find('>', domain) - domain);
    const std::size_t id = tag.find("id=\"");
    if (id != std::string_view::npos) {
      const std::size_t from = id + 4, to = tag.find('"', from);
      if (to != std::string_view::npos) c.domain_id = std::string(tag.substr(from, to - from));
    }
  }
  c.files = {file_uri(element(s, "IdentityCA")), file_uri(element(s, "IdentityCertificate")),
             file_uri(element(s, "PrivateKey")), file_uri(element(s, "PermissionsCA")),
             file_uri(element(s, "Governance")), file_uri(element(s, "Permissions"))};
  return c;
}

std::string cyclone_config_from_env() {
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (env == nullptr || *env == '\0') return {};
  const std::string uri = env;
  if (uri.find('<') != std::string::npos) return uri;  // inline XML
  std::string all;
  std::stringstream list(uri);
  for (std::string item; std::getline(list, item, ',');) {
    if (item.empty()) continue;
    all.append(read_text(file_uri(item)));
  }
  return all;
}

void preflight(std::string_view cyclone_xml, std::time_t now, long domain_id) {
  const ConfiguredSecurity c = parse_cyclone_config(cyclone_xml);
  if (!c.found) return;
  if (domain_id >= 0 && c.domain_id != "any" && c.domain_id != std::to_string(domain_id))
    throw SecurityError(std::string("DDS security: the configuration's Security is in <Domain id=\"")
                            .append(c.domain_id)
                            .append("\">, but the participant is on domain ")
                            .append(std::to_string(domain_id))
                            .append(", which it would join with no security: set the domain to ")
                            .append(c.domain_id)
                            .append(" (outputs.dds_domain) or the Domain id to \"any\""));
  if (c.shared_memory_enabled)
    throw SecurityError(
        "DDS security: the configuration enables SharedMemory, which would bypass the security "
        "plugins; set <SharedMemory><Enable>false</Enable></SharedMemory>");
  const std::vector<std::string> problems = check_participant(c.files, now);
  if (problems.empty()) return;
  std::string msg = "DDS security configuration refused:";
  for (const auto& p : problems) msg.append("\n  ").append(p);
  throw SecurityError(msg);
}

}  // namespace rotahrs::ipc::security
