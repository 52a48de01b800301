#include "retarget/dds/security.hpp"

#include <sys/stat.h>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "retarget/dds/errors.hpp"

namespace retarget::dds {
namespace {

namespace fs = std::filesystem;

// ---- OpenSSL ownership -------------------------------------------------------------------
struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct StoreFree {
  void operator()(X509_STORE* s) const { X509_STORE_free(s); }
};
struct StoreCtxFree {
  void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); }
};
struct Pkcs7Free {
  void operator()(PKCS7* p) const { PKCS7_free(p); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;

/// The newest OpenSSL error as text ("" if none), and the queue cleared.
std::string OpenSslError() {
  unsigned long code = 0;
  unsigned long last = 0;
  while ((code = ERR_get_error()) != 0) last = code;
  if (last == 0) return "";
  char buffer[256];
  ERR_error_string_n(last, buffer, sizeof buffer);
  return buffer;
}

[[noreturn]] void Fail(const SecurityFiles& files, const std::string& message) {
  throw DdsError("DDS Security (identity '" + files.identity + "' of " + files.dir + "): " + message +
                 ". See docs/SECURITY.md; `retarget security init DIR` makes a complete folder");
}

/// Checks that `path` is a readable regular file; `what` says what it is for the message.
void RequireFile(const SecurityFiles& files, const std::string& path, const std::string& what) {
  std::error_code error;
  if (!fs::exists(path, error)) Fail(files, what + " '" + path + "' does not exist");
  if (!fs::is_regular_file(path, error)) Fail(files, what + " '" + path + "' is not a file");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) Fail(files, what + " '" + path + "' cannot be read (permissions?)");
  std::fclose(f);
}

Bio OpenFile(const SecurityFiles& files, const std::string& path, const std::string& what) {
  RequireFile(files, path, what);
  Bio bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) Fail(files, what + " '" + path + "' cannot be opened: " + OpenSslError());
  return bio;
}

/// Every certificate (and CRL) of a PEM file, in a store; like Fast DDS's FileProvider::load_ca.
Store LoadCaStore(const SecurityFiles& files, const std::string& path, const std::string& what,
                  bool* has_crls = nullptr) {
  Bio bio = OpenFile(files, path, what);
  STACK_OF(X509_INFO)* infos = PEM_X509_INFO_read_bio(bio.get(), nullptr, nullptr, nullptr);
  if (infos == nullptr) Fail(files, what + " '" + path + "' is not a PEM certificate: " + OpenSslError());
  Store store(X509_STORE_new());
  int count = 0;
  for (int i = 0; i < sk_X509_INFO_num(infos); ++i) {
    X509_INFO* info = sk_X509_INFO_value(infos, i);
    if (info->x509 != nullptr) {
      X509_STORE_add_cert(store.get(), info->x509);
      ++count;
    }
    if (info->crl != nullptr) {
      X509_STORE_add_crl(store.get(), info->crl);
      if (has_crls != nullptr) *has_crls = true;
    }
  }
  sk_X509_INFO_pop_free(infos, X509_INFO_free);
  if (count == 0) Fail(files, what + " '" + path + "' holds no PEM certificate");
  return store;
}

Cert LoadCertificate(const SecurityFiles& files, const std::string& path, const std::string& what) {
  Bio bio = OpenFile(files, path, what);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) Fail(files, what + " '" + path + "' is not a PEM certificate: " + OpenSslError());
  return cert;
}

std::string SubjectRfc2253(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(size));
}

/// Subject names compared as Fast DDS does, loosely: attributes in any order, spaces around
/// ',' and '=' ignored.
std::vector<std::string> NameParts(const std::string& name) {
  std::vector<std::string> parts;
  std::string current;
  for (char c : name) {
    if (c == ',') {
      parts.push_back(current);
      current.clear();
    } else if (!std::isspace(static_cast<unsigned char>(c))) {
      current += c;
    }
  }
  if (!current.empty()) parts.push_back(current);
  std::sort(parts.begin(), parts.end());
  return parts;
}

/// The text between <tag> and </tag> from `from`, or nothing.
bool Element(const std::string& text, const std::string& tag, std::size_t from, std::size_t to, std::string* value) {
  const std::string open = "<" + tag + ">";
  const std::string close = "</" + tag + ">";
  const std::size_t a = text.find(open, from);
  if (a == std::string::npos || a >= to) return false;
  const std::size_t b = text.find(close, a);
  if (b == std::string::npos || b > to) return false;
  *value = text.substr(a + open.size(), b - a - open.size());
  return true;
}

/// "2026-12-16T20:00:00" as Fast DDS 2.9's PermissionsParser reads it (std::get_time + mktime:
/// local time); -1 if it does not parse.
std::time_t ParsePermissionsTime(const std::string& text) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%dT%T");
  if (in.fail()) return static_cast<std::time_t>(-1);
  tm.tm_isdst = -1;
  return std::mktime(&tm);
}

/// Verifies an S/MIME document signed by a certificate of `store`; returns the signed text.
std::string VerifySigned(const SecurityFiles& files, X509_STORE* store, const std::string& path,
                         const std::string& what) {
  Bio in = OpenFile(files, path, what);
  BIO* content = nullptr;
  std::unique_ptr<PKCS7, Pkcs7Free> p7(SMIME_read_PKCS7(in.get(), &content));
  Bio content_owner(content);
  if (!p7) Fail(files, what + " '" + path + "' is not an S/MIME signed document: " + OpenSslError());
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store, content, out.get(), PKCS7_TEXT) != 1) {
    Fail(files, what + " '" + path + "' is not signed by the permissions CA '" + files.permissions_ca +
                    "': " + OpenSslError());
  }
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(size));
}

std::string FormatTime(std::time_t t) {
  std::tm tm{};
  localtime_r(&t, &tm);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

bool PlainName(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  }
  return true;
}

}  // namespace

SecurityFiles SecurityFilesIn(const std::string& dir, const std::string& identity) {
  if (dir.empty()) throw DdsError("DDS Security: no security folder given (--security DIR)");
  if (!PlainName(identity)) {
    throw DdsError("DDS Security: identity '" + identity + "' is not a folder name of " + dir +
                   " (letters, digits, '-', '_', '.'), e.g. planner, executor, plant_sim, operator");
  }
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    throw DdsError("DDS Security: security folder '" + dir +
                   "' does not exist or is not a folder: make one with `retarget security init " + dir + "`");
  }
  const fs::path root = fs::absolute(dir, error);
  const fs::path mine = root / identity;
  if (!fs::is_directory(mine, error)) {
    throw DdsError("DDS Security: security folder '" + dir + "' has no identity '" + identity + "' (no folder " +
                   mine.string() + "; `retarget security init` makes planner, executor, plant_sim and operator)");
  }
  SecurityFiles files;
  files.dir = root.string();
  files.identity = identity;
  files.identity_ca = (root / "identity_ca.pem").string();
  if (fs::exists(root / "identity_crl.pem", error)) files.identity_crl = (root / "identity_crl.pem").string();
  files.identity_certificate = (mine / "cert.pem").string();
  files.private_key = (mine / "key.pem").string();
  files.permissions_ca = (root / "permissions_ca.pem").string();
  files.governance = (root / "governance.p7s").string();
  files.permissions = (mine / "permissions.p7s").string();
  return files;
}

void CheckSecurityFiles(const SecurityFiles& files) {
  ERR_clear_error();
  // Identity: CA, certificate signed by it and valid now, key matching and private.
  bool with_crl = false;  // as Fast DDS: CRLs in the CA file or an identity_crl file turn CRL checks on
  Store identity_store = LoadCaStore(files, files.identity_ca, "identity CA certificate", &with_crl);
  with_crl = with_crl || !files.identity_crl.empty();
  if (!files.identity_crl.empty()) {
    Bio crl_bio = OpenFile(files, files.identity_crl, "identity CRL");
    X509_CRL* crl = PEM_read_bio_X509_CRL(crl_bio.get(), nullptr, nullptr, nullptr);
    if (crl == nullptr) Fail(files, "identity CRL '" + files.identity_crl + "' is not a PEM CRL: " + OpenSslError());
    X509_STORE_add_crl(identity_store.get(), crl);
    X509_CRL_free(crl);
  }
  Cert cert = LoadCertificate(files, files.identity_certificate, "identity certificate");
  {
    std::unique_ptr<X509_STORE_CTX, StoreCtxFree> ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), identity_store.get(), cert.get(), nullptr);
    X509_STORE_CTX_set_flags(ctx.get(), (with_crl ? X509_V_FLAG_CRL_CHECK : 0) | X509_V_FLAG_CHECK_SS_SIGNATURE |
                                            X509_V_FLAG_POLICY_CHECK);
    if (X509_verify_cert(ctx.get()) != 1) {
      const int code = X509_STORE_CTX_get_error(ctx.get());
      Fail(files, "identity certificate '" + files.identity_certificate + "' is not accepted by the identity CA '" +
                      files.identity_ca + "': " + X509_verify_cert_error_string(code));
    }
  }
  RequireFile(files, files.private_key, "private key");
  struct stat st {};
  if (::stat(files.private_key.c_str(), &st) == 0 && (st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    Fail(files, "private key '" + files.private_key + "' is readable or writable by group or others (mode " + mode +
                    "): chmod 600 it");
  }
  {
    Bio bio = OpenFile(files, files.private_key, "private key");
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) Fail(files, "private key '" + files.private_key + "' is not an unencrypted PEM private key: " + OpenSslError());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      Fail(files, "private key '" + files.private_key + "' does not belong to the certificate '" +
                      files.identity_certificate + "'");
    }
  }
  // Access control: governance and permissions signed by the permissions CA; a grant for me.
  Store permissions_store = LoadCaStore(files, files.permissions_ca, "permissions CA certificate");
  const std::string governance = VerifySigned(files, permissions_store.get(), files.governance, "governance");
  if (governance.find("<domain_access_rules>") == std::string::npos) {
    Fail(files, "governance '" + files.governance + "' holds no <domain_access_rules>");
  }
  const std::string permissions = VerifySigned(files, permissions_store.get(), files.permissions, "permissions");
  const std::string subject = SubjectRfc2253(cert.get());
  const std::vector<std::string> subject_parts = NameParts(subject);
  const std::time_t now = std::time(nullptr);
  std::string found_but_invalid;
  std::size_t at = 0;
  while ((at = permissions.find("<grant", at)) != std::string::npos) {
    const std::size_t end = permissions.find("</grant>", at);
    if (end == std::string::npos) break;
    std::string name, not_before, not_after;
    if (Element(permissions, "subject_name", at, end, &name) && NameParts(name) == subject_parts) {
      Element(permissions, "not_before", at, end, &not_before);
      Element(permissions, "not_after", at, end, &not_after);
      const std::time_t from = ParsePermissionsTime(not_before);
      const std::time_t until = ParsePermissionsTime(not_after);
      if (from == static_cast<std::time_t>(-1) || until == static_cast<std::time_t>(-1)) {
        found_but_invalid = "its validity (not_before '" + not_before + "', not_after '" + not_after +
                            "') is not of the form 2026-01-31T23:59:59";
      } else if (now < from) {
        found_but_invalid = "it is not valid before " + not_before + " (now " + FormatTime(now) + ", local time)";
      } else if (now > until) {
        found_but_invalid = "it expired at " + not_after + " (now " + FormatTime(now) +
                            ", local time): issue a new permissions document";
      } else {
        return;  // a grant for me, valid now
      }
    }
    at = end;
  }
  if (!found_but_invalid.empty()) {
    Fail(files, "permissions '" + files.permissions + "' grant subject '" + subject + "', but " + found_but_invalid);
  }
  Fail(files, "permissions '" + files.permissions + "' hold no grant for subject '" + subject + "' of certificate '" +
                  files.identity_certificate + "'");
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityFiles& files) {
  const auto uri = [](const std::string& path) { return "file://" + path; };
  std::vector<std::pair<std::string, std::string>> p = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(files.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(files.identity_certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(files.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(files.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(files.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(files.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  if (!files.identity_crl.empty()) p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", uri(files.identity_crl));
  return p;
}

}  // namespace retarget::dds
