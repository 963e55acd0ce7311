#include "reflection_v1.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <set>

namespace grancyl::server {

namespace {

namespace pb = google::protobuf;
namespace refl = grpc::reflection::v1;

// The file first, then every file it imports, each once (the order gRPC's own servers use:
// grpcurl takes the first file as the answer and looks the symbol up in it). A client builds
// its own descriptor pool from these alone.
void add_with_imports(const pb::FileDescriptor* file, std::set<std::string>& sent,
                      refl::FileDescriptorResponse& out) {
  if (!sent.insert(file->name()).second) return;
  pb::FileDescriptorProto proto;
  file->CopyTo(&proto);
  proto.SerializeToString(out.add_file_descriptor_proto());
  for (int i = 0; i < file->dependency_count(); ++i)
    add_with_imports(file->dependency(i), sent, out);
}

void set_error(refl::ServerReflectionResponse& r, grpc::StatusCode code, const std::string& msg) {
  auto* e = r.mutable_error_response();
  e->set_error_code(static_cast<int>(code));
  e->set_error_message(msg);
}

void set_file(refl::ServerReflectionResponse& r, const pb::FileDescriptor* file,
              const std::string& not_found) {
  if (file == nullptr) return set_error(r, grpc::StatusCode::NOT_FOUND, not_found);
  std::set<std::string> sent;
  add_with_imports(file, sent, *r.mutable_file_descriptor_response());
}

}  // namespace

ReflectionV1Service::ReflectionV1Service(std::vector<std::string> services,
                                         std::shared_ptr<const TokenAuth> auth)
    : services_(std::move(services)), auth_(std::move(auth)) {}

refl::ServerReflectionResponse ReflectionV1Service::answer(
    const refl::ServerReflectionRequest& req) const {
  const pb::DescriptorPool* pool = pb::DescriptorPool::generated_pool();
  refl::ServerReflectionResponse r;
  r.set_valid_host(req.host());
  *r.mutable_original_request() = req;
  switch (req.message_request_case()) {
    case refl::ServerReflectionRequest::kListServices:
      for (const std::string& name : services_)
        r.mutable_list_services_response()->add_service()->set_name(name);
      break;
    case refl::ServerReflectionRequest::kFileByFilename:
      set_file(r, pool->FindFileByName(req.file_by_filename()),
               "no file named \"" + req.file_by_filename() + "\"");
      break;
    case refl::ServerReflectionRequest::kFileContainingSymbol:
      set_file(r, pool->FindFileContainingSymbol(req.file_containing_symbol()),
               "no symbol \"" + req.file_containing_symbol() + "\"");
      break;
    case refl::ServerReflectionRequest::kFileContainingExtension: {
      const auto& ext = req.file_containing_extension();
      const pb::Descriptor* type = pool->FindMessageTypeByName(ext.containing_type());
      const pb::FieldDescriptor* field =
          type ? pool->FindExtensionByNumber(type, ext.extension_number()) : nullptr;
      set_file(r, field ? field->file() : nullptr,
               "no extension " + std::to_string(ext.extension_number()) + " of \"" +
                   ext.containing_type() + "\"");
      break;
    }
    case refl::ServerReflectionRequest::kAllExtensionNumbersOfType: {
      const std::string& name = req.all_extension_numbers_of_type();
      const pb::Descriptor* type = pool->FindMessageTypeByName(name);
      if (type == nullptr) {
        set_error(r, grpc::StatusCode::NOT_FOUND, "no message type \"" + name + "\"");
        break;
      }
      std::vector<const pb::FieldDescriptor*> fields;
      pool->FindAllExtensions(type, &fields);
      auto* out = r.mutable_all_extension_numbers_response();
      out->set_base_type_name(name);
      for (const auto* f : fields) out->add_extension_number(f->number());
      break;
    }
    case refl::ServerReflectionRequest::MESSAGE_REQUEST_NOT_SET:
      set_error(r, grpc::StatusCode::INVALID_ARGUMENT,
                "the request asks nothing: set one of file_by_filename, file_containing_symbol, "
                "file_containing_extension, all_extension_numbers_of_type, list_services");
      break;
  }
  return r;
}

grpc::Status ReflectionV1Service::ServerReflectionInfo(
    grpc::ServerContext* ctx,
    grpc::ServerReaderWriter<refl::ServerReflectionResponse, refl::ServerReflectionRequest>*
        stream) {
  if (auth_) {
    const grpc::Status st =
        auth_->authenticate(*ctx, "/grpc.reflection.v1.ServerReflection/ServerReflectionInfo");
    if (!st.ok()) return st;
  }
  refl::ServerReflectionRequest req;
  while (stream->Read(&req)) {
    if (!stream->Write(answer(req))) break;  // the client has gone
  }
  return grpc::Status::OK;
}

}  // namespace grancyl::server
