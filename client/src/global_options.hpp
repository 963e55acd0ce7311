// Options shared by every grancyl-client command.
#pragma once

#include <string>

namespace grancyl::client {

struct GlobalOptions {
  std::string server = "127.0.0.1:50051";  // host:port of grancyld
  std::string tls_ca;                      // PEM roots; empty: plaintext
  std::string tls_cert;                    // client certificate chain (PEM), for mutual TLS
  std::string tls_key;                     // its private key (PEM)
  std::string tls_server_name;             // name to check the server's certificate against
  std::string token;                       // sent as `authorization: Bearer TOKEN`
  bool json = false;                       // machine-readable output
  double timeout = 10;                     // seconds per call (and to connect for streams)
};

}  // namespace grancyl::client
