// A throwaway PKI for the TLS tests, made with the openssl command-line tool at test time:
// a CA, a server certificate for 127.0.0.1 / localhost signed by it, a client certificate
// signed by it, and an unrelated second CA. Header-only so the client tests can use it too.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace grancyl::test {

struct TestPki {
  std::filesystem::path ca, server_cert, server_key, client_cert, client_key, other_ca;
  bool ok = false;
  std::string error;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes the PKI into `dir`. ok is false (and error says why) when openssl is missing or fails.
inline TestPki make_test_pki(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  TestPki p;
  fs::create_directories(dir);
  const std::string d = dir.string();
  auto run = [&](const std::string& cmd) {
    const std::string full = "cd '" + d + "' && " + cmd + " >>openssl.log 2>&1";
    return std::system(full.c_str()) == 0;
  };
  if (std::system("openssl version >/dev/null 2>&1") != 0) {
    p.error = "no openssl command";
    return p;
  }
  {
    std::ofstream ext(dir / "server.ext");
    ext << "subjectAltName=DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n";
    std::ofstream cext(dir / "client.ext");
    cext << "extendedKeyUsage=clientAuth\n";
  }
  const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  const bool ok =
      run("openssl req -x509 " + key +
          " -keyout ca.key -out ca.pem -days 2 -subj '/CN=grancyl test CA'") &&
      run("openssl req -x509 " + key +
          " -keyout other-ca.key -out other-ca.pem -days 2 -subj '/CN=other CA'") &&
      run("openssl req " + key + " -keyout server.key -out server.csr -subj '/CN=localhost'") &&
      run("openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out "
          "server.pem "
          "-days 2 -extfile server.ext") &&
      run("openssl req " + key +
          " -keyout client.key -out client.csr -subj '/CN=grancyl test client'") &&
      run("openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out "
          "client.pem "
          "-days 2 -extfile client.ext");
  if (!ok) {
    p.error = "openssl failed: " + slurp(dir / "openssl.log");
    return p;
  }
  p.ca = dir / "ca.pem";
  p.server_cert = dir / "server.pem";
  p.server_key = dir / "server.key";
  p.client_cert = dir / "client.pem";
  p.client_key = dir / "client.key";
  p.other_ca = dir / "other-ca.pem";
  p.ok = true;
  return p;
}

}  // namespace grancyl::test
