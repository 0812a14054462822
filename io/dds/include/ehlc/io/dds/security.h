// DDS Security for ehlc's participants (docs/security.md): the <Security> section of Cyclone's
// configuration for one identity's directory, as security/make_test_pki.sh lays it out, with the
// plugins this build found. EHLC_DDS_SECURITY=DIR adds it to every domain ehlc creates.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

namespace ehlc::io::dds {

/// Whether CMake found Cyclone's three DDS Security plugins (libdds_security_{auth,ac,crypto})
/// when this build was configured; without them no domain can be secured.
bool security_plugins_found() noexcept;

/// Where they are (full paths), as compiled in: "" when not found.
struct SecurityPlugins {
  const char* authentication;
  const char* access_control;
  const char* cryptographic;
};
SecurityPlugins security_plugins() noexcept;

/// The files of one identity's directory: what a node with that identity needs, and nothing more.
inline constexpr std::array<const char*, 6> kIdentityFiles = {
    "identity.pem", "identity_key.pem", "identity_ca.pem", "permissions_ca.pem", "governance.p7s", "permissions.p7s"};

/// A configuration fragment, <Domain Id="any"><Security>...</Security></Domain>, that makes a
/// domain's participants authenticate as the identity in `identity_dir` under its governance and
/// permissions. Throws std::invalid_argument naming what is missing: a file of kIdentityFiles,
/// or the plugins (security_plugins_found()).
std::string security_configuration(const std::filesystem::path& identity_dir);

/// The identity directory that EHLC_DDS_SECURITY names; nothing when it is unset or empty.
std::optional<std::filesystem::path> security_from_environment();

}  // namespace ehlc::io::dds
