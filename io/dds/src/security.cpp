#include "ehlc/io/dds/security.h"

#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "embedded_dds.h"

namespace ehlc::io::dds {
namespace {

// The text of an XML attribute or element: a path may hold any of these.
std::string security_xml_escaped(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// Cyclone reads "file:" URIs itself; a missing file would show only as a participant that
// cannot be created ("Error"), so each is checked here and named.
std::string identity_file_uri(const std::filesystem::path& dir, const char* name) {
  const std::filesystem::path p = dir / name;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    throw std::invalid_argument("DDS Security identity " + dir.string() + ": no file " + p.string() +
                                " (security/make_test_pki.sh makes one; docs/security.md)");
  }
  return "file:" + security_xml_escaped(p.string());
}

std::string plugin_library(const char* path) { return "<Library path=\"" + security_xml_escaped(path) + "\"/>"; }

}  // namespace

SecurityPlugins security_plugins() noexcept {
  return {kSecurityAuthenticationPlugin, kSecurityAccessControlPlugin, kSecurityCryptographicPlugin};
}

bool security_plugins_found() noexcept {
  const SecurityPlugins p = security_plugins();
  return p.authentication[0] != '\0' && p.access_control[0] != '\0' && p.cryptographic[0] != '\0';
}

std::string security_configuration(const std::filesystem::path& identity_dir) {
  if (!security_plugins_found()) {
    throw std::invalid_argument("DDS Security identity " + identity_dir.string() +
                                ": this build of ehlc found no DDS Security plugins (libdds_security_auth, _ac, "
                                "_crypto) when it was configured; Debian's libddsc0debian ships them");
  }
  const std::filesystem::path dir = std::filesystem::absolute(identity_dir);
  const SecurityPlugins p = security_plugins();
  const auto file = [&dir](const char* tag, const char* name) {
    return std::string("<") + tag + ">" + identity_file_uri(dir, name) + "</" + tag + ">";
  };
  std::string c = "<Domain Id=\"any\"><Security><Authentication>";
  c += plugin_library(p.authentication);
  c += file("IdentityCertificate", "identity.pem");
  c += file("PrivateKey", "identity_key.pem");
  c += file("IdentityCA", "identity_ca.pem");
  c += "</Authentication><AccessControl>";
  c += plugin_library(p.access_control);
  c += file("PermissionsCA", "permissions_ca.pem");
  c += file("Governance", "governance.p7s");
  c += file("Permissions", "permissions.p7s");
  c += "</AccessControl><Cryptographic>";
  c += plugin_library(p.cryptographic);
  c += "</Cryptographic></Security></Domain>";
  return c;
}

std::optional<std::filesystem::path> security_from_environment() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): getenv races only with setenv, which ehlc never calls
  const char* dir = std::getenv("EHLC_DDS_SECURITY");
  if (dir == nullptr || dir[0] == '\0') return std::nullopt;
  return std::filesystem::path(dir);
}

}  // namespace ehlc::io::dds
