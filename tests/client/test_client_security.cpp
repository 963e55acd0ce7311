// grancyl-client's --tls-ca / --tls-cert / --tls-key / --token and `health` against a real
// grancyld with TLS, client certificates and bearer tokens (a throwaway PKI made with openssl).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "process.hpp"
#include "test_pki.hpp"

namespace fs = std::filesystem;
using grancyl::test::BackgroundProcess;
using grancyl::test::ProcessResult;
using grancyl::test::read_text;
using grancyl::test::run_process;

namespace {

const std::string kClient = GRANCYL_CLIENT_BIN;
const std::string kDaemon = GRANCYLD_BIN;
const std::string kToken = "client-test-token-5d1e";

class ClientSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("grancyl_client_sec_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data");
    pki_ = grancyl::test::make_test_pki(dir_ / "pki");
    std::ofstream(dir_ / "tokens") << kToken << "\n";
    fs::permissions(dir_ / "tokens", fs::perms::owner_read | fs::perms::owner_write);
  }
  void TearDown() override {
    if (daemon_) {
      daemon_->signal(SIGTERM);
      daemon_->wait(std::chrono::seconds(30));
      if (HasFailure()) std::cerr << "---- grancyld ----\n" << daemon_->err() << daemon_->out();
    }
    daemon_.reset();
    fs::remove_all(dir_);
  }

  void start(std::vector<std::string> extra) {
    const fs::path port_file = dir_ / "port";
    std::vector<std::string> argv{kDaemon,
                                  "--listen",
                                  "127.0.0.1:0",
                                  "--port-file",
                                  port_file.string(),
                                  "--data-dir",
                                  (dir_ / "data").string(),
                                  "--log-level",
                                  "info"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    daemon_ = std::make_unique<BackgroundProcess>(argv, dir_, "grancyld");
    for (int i = 0; i < 300 && address_.empty(); ++i) {
      std::string port = read_text(port_file);
      if (!port.empty() && port.back() == '\n') {
        port.pop_back();
        address_ = "127.0.0.1:" + port;
        break;
      }
      ASSERT_EQ(daemon_->wait(std::chrono::milliseconds(0)), -1)
          << "grancyld exited: " << daemon_->err();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_FALSE(address_.empty());
  }

  ProcessResult client(std::vector<std::string> args) const {
    std::vector<std::string> full{kClient, "--server", address_, "--timeout", "10"};
    full.insert(full.end(), args.begin(), args.end());
    return run_process(full, std::chrono::seconds(60));
  }

  fs::path dir_;
  std::string address_;
  grancyl::test::TestPki pki_;
  std::unique_ptr<BackgroundProcess> daemon_;
};

TEST_F(ClientSecurity, HealthOnPlaintext) {
  start({});
  ProcessResult r = client({"health"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "SERVING\n");
  r = client({"--json", "health", "--service", "grancyl.v1.Grancyl"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "{\"service\":\"grancyl.v1.Grancyl\",\"status\":\"SERVING\"}\n");
  r = client({"health", "--service", "no.such.Service"});
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
}

TEST(ClientHealth, NoServerIsUnreachable) {
  const ProcessResult r =
      run_process({kClient, "--server", "127.0.0.1:1", "--timeout", "2", "health"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
}

// TLS against a plaintext daemon says so, in one line without gRPC's own log lines (an
// "ssl_transport_security.cc" handshake error came first), for a call and for a stream.
TEST_F(ClientSecurity, TlsAgainstPlaintextSaysSo) {
  if (!pki_.ok) GTEST_SKIP() << pki_.error;
  start({});
  const std::string expected = "grancyl-client: cannot reach grancyld at " + address_ +
                               " over TLS: the server may not use TLS (leave out --tls-ca for a "
                               "plaintext grancyld)\n";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"list"}, {"events", "r1", "--follow"}}) {
    std::vector<std::string> full{kClient, "--server", address_,        "--timeout",
                                  "2",     "--tls-ca", pki_.ca.string()};
    full.insert(full.end(), args.begin(), args.end());
    const ProcessResult r = run_process(full, std::chrono::seconds(60));
    EXPECT_EQ(r.exit_code, 4) << args[0] << "\n" << r.err;
    EXPECT_EQ(r.err, expected) << args[0];
  }
}

TEST_F(ClientSecurity, TlsAndTokens) {
  if (!pki_.ok) GTEST_SKIP() << pki_.error;
  start({"--tls-cert", pki_.server_cert.string(), "--tls-key", pki_.server_key.string(),
         "--token-file", (dir_ / "tokens").string()});
  const std::string ca = pki_.ca.string();
  // Health needs TLS, not a token.
  ProcessResult r = client({"--tls-ca", ca, "health"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // The right token works, from the flag or from $GRANCYL_TOKEN.
  r = client({"--tls-ca", ca, "--token", kToken, "list"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = run_process({"/usr/bin/env", "GRANCYL_TOKEN=" + kToken, kClient, "--server", address_,
                   "--tls-ca", ca, "list"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // No token, a wrong one: UNAUTHENTICATED, with the hint.
  r = client({"--tls-ca", ca, "list"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--token"), std::string::npos) << r.err;
  r = client({"--tls-ca", ca, "--token", "not-the-token", "list"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  // Plaintext, or TLS with a CA that did not sign the server's certificate: no connection,
  // and the message says which (not "is it running?").
  r = client({"--token", kToken, "list"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("it may require TLS: check --tls-ca"), std::string::npos) << r.err;
  r = client({"--tls-ca", pki_.other_ca.string(), "--token", kToken, "list"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("not signed by the CA in --tls-ca"), std::string::npos) << r.err;
  // A name the certificate does not hold fails the check; one it holds passes.
  r = client({"--tls-ca", ca, "--tls-server-name", "elsewhere.example", "--token", kToken, "list"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("check --tls-server-name"), std::string::npos) << r.err;
  r = client({"--tls-ca", ca, "--tls-server-name", "localhost", "--token", kToken, "list"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // A stream with the token (submit --wait follows the run).
  std::ofstream(dir_ / "s.toml")
      << "revolutions = 0.05\nthreads = 1\n[drum]\ndiameter = 10.0\nlength = 8.0\n"
         "omega = 0.5\n[fill]\nn = 100\n[output]\nsample_interval = 0.01\n";
  r = client({"--tls-ca", ca, "--token", kToken, "submit", (dir_ / "s.toml").string(), "--wait"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // The daemon's log has the refusals and never the token.
  const std::string log = daemon_->err() + daemon_->out();
  EXPECT_NE(log.find("unauthenticated call"), std::string::npos) << log;
  EXPECT_EQ(log.find(kToken), std::string::npos);
}

TEST_F(ClientSecurity, ClientCertificates) {
  if (!pki_.ok) GTEST_SKIP() << pki_.error;
  start({"--tls-cert", pki_.server_cert.string(), "--tls-key", pki_.server_key.string(),
         "--tls-client-ca", pki_.ca.string()});
  const std::string ca = pki_.ca.string();
  ProcessResult r = client({"--tls-ca", ca, "--tls-cert", pki_.client_cert.string(), "--tls-key",
                            pki_.client_key.string(), "list"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = client({"--tls-ca", ca, "list"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("client certificate"), std::string::npos) << r.err;
  // Usage errors: a certificate without its key, or without TLS.
  r = client({"--tls-ca", ca, "--tls-cert", pki_.client_cert.string(), "list"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = client(
      {"--tls-cert", pki_.client_cert.string(), "--tls-key", pki_.client_key.string(), "list"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = client({"--tls-ca", (dir_ / "missing.pem").string(), "list"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
