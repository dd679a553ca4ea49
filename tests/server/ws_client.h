// A blocking WebSocket client (Beast) for the server's protocol tests and benchmark: every call
// has a deadline, so a server that hangs fails a test instead of stalling it.
#pragma once

// clang-format off
// first: Boost 1.74's asio/awaitable.hpp uses std::exchange without including <utility>
#include <utility>
// clang-format on

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <optional>
#include <string>

namespace tandem::testing {

class WsClient {
 public:
  // Connects to 127.0.0.1:port and upgrades on `path`; false (with error()) on failure.
  bool Connect(int port, const std::string& path,
               std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    namespace beast = boost::beast;
    boost::asio::ip::tcp::resolver resolver(ioc_);
    ws_.emplace(ioc_);
    auto& tcp = beast::get_lowest_layer(*ws_);
    tcp.expires_after(timeout);
    beast::error_code ec;
    tcp.connect(boost::asio::ip::tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"),
                                               static_cast<unsigned short>(port)),
                ec);
    if (!ec) tcp.socket().set_option(boost::asio::ip::tcp::no_delay(true), ec);
    if (!ec) ws_->handshake("127.0.0.1:" + std::to_string(port), path, ec);
    tcp.expires_never();
    ws_->read_message_max(64 << 20);
    error_ = ec;
    return !ec;
  }

  bool SendText(const std::string& text) { return Write(text, false); }
  bool SendBinary(const std::string& bytes) { return Write(bytes, true); }

  // The next message, or nullopt on close, error or timeout (then closed() tells which).
  std::optional<std::string> Read(
      std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    namespace beast = boost::beast;
    beast::get_lowest_layer(*ws_).expires_after(timeout);
    beast::flat_buffer buffer;
    beast::error_code ec;
    ws_->read(buffer, ec);
    beast::get_lowest_layer(*ws_).expires_never();
    error_ = ec;
    if (ec) return std::nullopt;
    return beast::buffers_to_string(buffer.data());
  }

  // Reads until a message contains `needle`, or gives up after `timeout`.
  std::optional<std::string> ReadUntil(
      const std::string& needle,
      std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      auto m = Read(std::chrono::duration_cast<std::chrono::milliseconds>(
          end - std::chrono::steady_clock::now() + std::chrono::milliseconds(1)));
      if (!m) return std::nullopt;
      if (m->find(needle) != std::string::npos) return m;
    }
    return std::nullopt;
  }

  // True once the server closed the connection (a close frame or EOF).
  bool closed() const {
    namespace ws = boost::beast::websocket;
    return error_ == ws::error::closed || error_ == boost::asio::error::eof ||
           error_ == boost::asio::error::connection_reset ||
           error_ == boost::beast::http::error::end_of_stream;
  }
  boost::beast::error_code error() const { return error_; }
  void Close() {
    boost::beast::error_code ec;
    boost::beast::get_lowest_layer(*ws_).expires_after(std::chrono::milliseconds(1000));
    ws_->close(boost::beast::websocket::close_code::normal, ec);
  }
  // Drops the TCP connection without a close frame.
  void Abort() {
    boost::beast::error_code ec;
    boost::beast::get_lowest_layer(*ws_).socket().close(ec);
  }

 private:
  bool Write(const std::string& data, bool binary) {
    boost::beast::get_lowest_layer(*ws_).expires_after(std::chrono::milliseconds(3000));
    ws_->binary(binary);
    boost::beast::error_code ec;
    ws_->write(boost::asio::buffer(data), ec);
    boost::beast::get_lowest_layer(*ws_).expires_never();
    error_ = ec;
    return !ec;
  }

  boost::asio::io_context ioc_;
  std::optional<boost::beast::websocket::stream<boost::beast::tcp_stream>> ws_;
  boost::beast::error_code error_;
};

}  // namespace tandem::testing
