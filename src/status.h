// Status-style error reporting for every stage: no exceptions cross the public API.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace hexsort {

// Exit codes of the CLI follow these values.
enum class ErrorCode { kOk = 0, kBadInput = 1, kUsage = 2, kInternal = 3 };

class Status {
 public:
  Status() = default;
  static Status Ok() { return {}; }
  static Status BadInput(std::string message) { return {ErrorCode::kBadInput, std::move(message)}; }
  static Status Usage(std::string message) { return {ErrorCode::kUsage, std::move(message)}; }
  static Status Internal(std::string message) { return {ErrorCode::kInternal, std::move(message)}; }

  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none.
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {}  // NOLINT: implicit by design

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T& operator*() { return *value_; }
  const T& operator*() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace hexsort
