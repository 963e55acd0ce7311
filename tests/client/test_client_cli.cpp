// The grancyl-client binary without a server: usage errors (exit 2), help (exit 0) and a
// closed port (exit 4 with a one-line message that says what to do).
#include <gtest/gtest.h>
#include <netdb.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "closed_port.hpp"
#include "process.hpp"

using grancyl::test::closed_port_address;
using grancyl::test::run_process;

namespace {

const std::string kClient = GRANCYL_CLIENT_BIN;

grancyl::test::ProcessResult client(std::vector<std::string> args) {
  args.insert(args.begin(), kClient);
  return run_process(args);
}

}  // namespace

TEST(ClientCli, HelpEverywhere) {
  auto r = client({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"submit", "list", "status", "pause", "resume", "checkpoint", "cancel",
                          "events", "watch", "fetch", "snapshot", "plot"}) {
    EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
    const auto h = client({cmd, "--help"});
    EXPECT_EQ(h.exit_code, 0) << cmd;
    EXPECT_NE(h.out.find("Usage:"), std::string::npos) << cmd;
  }
  EXPECT_NE(r.out.find("--server"), std::string::npos);
  EXPECT_NE(r.out.find("--token"), std::string::npos);
  EXPECT_NE(r.out.find("--tls-ca"), std::string::npos);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
  EXPECT_NE(r.out.find("--timeout"), std::string::npos);
}

TEST(ClientCli, UsageErrorsExit2) {
  const std::vector<std::vector<std::string>> bad = {
      {},                                         // no command
      {"frobnicate"},                             // unknown command
      {"status"},                                 // missing id
      {"submit"},                                 // missing scene
      {"submit", "x.toml", "--start", "--wait"},  // exclusive flags
      {"fetch", "r1"},                            // missing --out
      {"snapshot", "r1", "--out", "f.h5", "--species", "medium"},
      {"list", "--timeout", "-3"},
      {"plot", "--out", "dir"},  // neither id nor --file
      {"plot", "r1", "--file", "t.h5", "--out", "dir"},
      {"submit", "/nonexistent/scene.toml"},  // unreadable input
      {"--tls-ca", "/nonexistent/ca.pem", "list"},
      {"--server", closed_port_address(), "snapshot", "r1", "--out", "f.h5", "--slab", "9:1"},
      // Refused before any call (the port is closed, so a call would exit 4, not 2).
      {"--server", closed_port_address(), "--timeout", "nan", "status", "r1"},
      {"--server", closed_port_address(), "--timeout", "inf", "status", "r1"},
      {"--server", closed_port_address(), "steer", "r1", "nan"},
      {"--server", closed_port_address(), "steer", "r1", "0"},
      {"--server", closed_port_address(), "submit", "/tmp"},  // a directory
      {"--server", closed_port_address(), "snapshot", "r1", "--out", "f.h5", "--fraction", "0"},
      {"--server", closed_port_address(), "snapshot", "r1", "--out", "/nonexistent/f.h5"},
#ifdef GRANCYL_TEST_HAVE_RENDER
      {"--server", closed_port_address(), "render", "--run", "r1", "--size", "5x5", "-o", "a.png"},
      {"--server", closed_port_address(), "render", "--run", "r1"},  // no --out
      {"--server", closed_port_address(), "render", "--run", "r1", "--ids", "3,x", "-o", "a.png"},
      {"--server", closed_port_address(), "render", "--run", "r1", "--z", "9:1", "-o", "a.png"},
#endif
  };
  for (const auto& args : bad) {
    const auto r = client(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << joined;
  }
  // A misspelt command is named as such, with the commands there are (CLI11 alone said only
  // that a subcommand is required), also after global options.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"stauts", "r1"}, {"--server", "h:1", "stauts"}}) {
    const auto r = client(args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("unknown command 'stauts'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("status"), std::string::npos) << r.err;
  }
  const auto help = client({"help"});
  EXPECT_NE(help.err.find("grancyl-client --help"), std::string::npos) << help.err;
  // A misspelt option is not a command.
  const auto option = client({"--bogus"});
  EXPECT_EQ(option.exit_code, 2);
  EXPECT_NE(option.err.find("unknown option '--bogus'"), std::string::npos) << option.err;
}

TEST(ClientCli, ClosedPortExits4WithAHint) {
  const std::string addr = closed_port_address();
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"list"},
                                             {"status", "r1"},
                                             {"pause", "r1"},
                                             {"cancel", "r1"},
                                             {"events", "r1"},
                                             {"events", "r1", "--follow"},
                                             {"watch", "r1"},
                                             {"fetch", "r1", "--out", "/tmp/grancyl-never"},
                                             {"plot", "r1", "--out", "/tmp/grancyl-never"}}) {
    std::vector<std::string> full{"--server", addr, "--timeout", "2"};
    full.insert(full.end(), args.begin(), args.end());
    const auto r = client(full);
    EXPECT_EQ(r.exit_code, 4) << args[0] << "\n" << r.err;
    EXPECT_EQ(r.err, "grancyl-client: cannot reach grancyld at " + addr +
                         ": is it running? start it with `grancyld --data-dir DIR`\n")
        << args[0];
    EXPECT_TRUE(r.out.empty()) << args[0];
  }
}

// A --server that is no address and a TLS file that is not PEM are usage errors found before
// connecting (they were "cannot reach grancyld ... is it running?", exit 4, after gRPC's own
// log lines), each named with its option.
TEST(ClientCli, BadAddressesAndNonPemFilesAreUsageErrors) {
  for (const char* address : {"garbage", "[::1", "127.0.0.1:99999", "127.0.0.1:"}) {
    const auto r = client({"--server", address, "--timeout", "2", "list"});
    EXPECT_EQ(r.exit_code, 2) << address << "\n" << r.err;
    EXPECT_EQ(r.err.rfind(std::string("grancyl-client: --server ") + address + ": ", 0), 0u)
        << r.err;
    EXPECT_NE(r.err.find("HOST:PORT"), std::string::npos) << r.err;
  }
  const std::string not_pem = ::testing::TempDir() + "grancyl_client_not_pem.txt";
  std::ofstream(not_pem) << "just a host name\n";
  const auto r =
      client({"--server", closed_port_address(), "--timeout", "2", "--tls-ca", not_pem, "list"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "grancyl-client: --tls-ca " + not_pem +
                       ": not a PEM file (no \"-----BEGIN CERTIFICATE-----\" line): give a PEM "
                       "file with the server's CA certificate\n");
  std::remove(not_pem.c_str());
}

// A host name that does not resolve is said to be one (exit 4), without gRPC's log lines.
TEST(ClientCli, UnresolvableHostSaysSo) {
  // Only where DNS answers "no such name" at once (without a resolver gRPC's would time out).
  const auto t0 = std::chrono::steady_clock::now();
  addrinfo* found = nullptr;
  const int rc = getaddrinfo("nohost.invalid", "5", nullptr, &found);
  if (found) freeaddrinfo(found);
  if (rc != EAI_NONAME || std::chrono::steady_clock::now() - t0 > std::chrono::seconds(2))
    GTEST_SKIP() << "no quick DNS answer for nohost.invalid here (getaddrinfo: " << gai_strerror(rc)
                 << ")";
  const auto r = client({"--server", "nohost.invalid:5", "--timeout", "10", "list"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(r.err,
            "grancyl-client: cannot reach grancyld at nohost.invalid:5: the host name does not "
            "resolve; check --server\n");
}

TEST(ClientCli, GlobalOptionsAfterTheCommand) {
  // --server after the command works as well as before it.
  const auto r = client({"list", "--server", closed_port_address(), "--json"});
  EXPECT_EQ(r.exit_code, 4);
}
