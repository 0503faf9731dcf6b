#include "msd_vo/ros/parameter_loader.h"

#include "msd_vo/core/parameter_check.h"

#include "msd_vo/core/parameters.h"

#include <xmlrpcpp/XmlRpcValue.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

namespace msd_vo
{

namespace
{

bool parsesAsNumber(const std::string& text, double& value)
{
  if (text.empty())
    return false;
  char* end = nullptr;
  const double parsed = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(parsed))
    return false;
  value = parsed;
  return true;
}

std::string typeName(const XmlRpc::XmlRpcValue& value)
{
  switch (value.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a bool";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a floating-point number";
    case XmlRpc::XmlRpcValue::TypeString:
      return "a string";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a dictionary";
    default:
      return "of another type";
  }
}

// NodeHandle::param() silently keeps the default when the server holds a value of another type
// (e.g. "30" as a string, or 0.5 for an integer); a mature node refuses that, so values are
// fetched as XmlRpc and their types checked here.
class TypedReader
{
public:
  TypedReader(const ros::NodeHandle& nh, ParameterReport& report) : nh_(nh), report_(report)
  {
  }

  void read(const std::string& name, bool& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeBoolean)
      value = static_cast<bool>(v);
    else
      wrongType(name, v, "true or false");
  }

  void read(const std::string& name, int& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      value = static_cast<int>(v);
    else
      wrongType(name, v, "an integer");
  }

  void read(const std::string& name, unsigned int& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt && static_cast<int>(v) >= 0)
      value = static_cast<unsigned int>(static_cast<int>(v));
    else
      wrongType(name, v, "a non-negative integer");
  }

  void read(const std::string& name, double& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble)
      value = static_cast<double>(v);
    else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      value = static_cast<int>(v);
    else if (v.getType() == XmlRpc::XmlRpcValue::TypeString && parsesAsNumber(static_cast<std::string>(v), value))
    {
      // rosparam reads YAML 1.1, where 1e-08 (no dot) is a string; yaml-cpp reads it as a number.
      report_.warnings.push_back(nh_.resolveName(name) + " is the string '" + static_cast<std::string>(v) +
                                 "' on the parameter server, read as a number; write it with a dot (e.g. 1.0e-08) "
                                 "so that rosparam loads a number");
    }
    else
      wrongType(name, v, "a number");
  }

  void read(const std::string& name, std::vector<int>& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeArray)
    {
      wrongType(name, v, "a list of integers, e.g. [9, 15, 25]");
      return;
    }
    std::vector<int> out;
    for (int i = 0; i < v.size(); ++i)
    {
      if (v[i].getType() != XmlRpc::XmlRpcValue::TypeInt)
      {
        wrongType(name, v[i], "a list of integers, e.g. [9, 15, 25]");
        return;
      }
      out.push_back(static_cast<int>(v[i]));
    }
    value = out;
  }

  void read(const std::string& name, std::string& value)
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, v))
      return;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeString)
      value = static_cast<std::string>(v);
    else
      wrongType(name, v, "a string");
  }

  /// Names of the members of a dictionary parameter (empty when absent or not a dictionary).
  std::vector<std::string> members(const std::string& name)
  {
    std::vector<std::string> out;
    XmlRpc::XmlRpcValue v;
    if (!nh_.getParam(name, v))
      return out;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    {
      report_.errors.push_back(nh_.resolveName(name) +
                               " must be a dictionary of parameters (as in config/msd_vo.yaml), "
                               "got " +
                               typeName(v));
      return out;
    }
    for (auto it = v.begin(); it != v.end(); ++it)
      out.push_back(it->first);
    return out;
  }

private:
  bool fetch(const std::string& name, XmlRpc::XmlRpcValue& value)
  {
    return nh_.getParam(name, value);
  }

  void wrongType(const std::string& name, const XmlRpc::XmlRpcValue& value, const char* expected)
  {
    report_.errors.push_back(nh_.resolveName(name) + " must be " + expected + ", got " + typeName(value));
  }

  const ros::NodeHandle& nh_;
  ParameterReport& report_;
};

class PipelineReader : public ParameterVisitor
{
public:
  explicit PipelineReader(TypedReader& reader) : reader_(reader)
  {
  }
  void visit(const std::string& name, bool& value, const char*) override
  {
    reader_.read(name, value);
  }
  void visit(const std::string& name, int& value, const char*) override
  {
    reader_.read(name, value);
  }
  void visit(const std::string& name, unsigned int& value, const char*) override
  {
    reader_.read(name, value);
  }
  void visit(const std::string& name, double& value, const char*) override
  {
    reader_.read(name, value);
  }
  void visit(const std::string& name, std::vector<int>& value, const char*) override
  {
    reader_.read(name, value);
  }
  void visit(const std::string& name, std::string& value, const char*) override
  {
    reader_.read(name, value);
  }

private:
  TypedReader& reader_;
};

/// The ~diagnostics/ parameters by name (without the section): the one list that loading, the
/// unknown-name check and the printout walk. @p Params is DiagnosticsParams, const or not.
template <typename Params, typename Visit>
void forEachDiagnosticsParameter(Params& d, Visit&& visit)
{
  visit("period", d.period);
  visit("min_rate", d.min_rate);
  visit("max_rate", d.max_rate);
  visit("time_budget_ms", d.time_budget_ms);
  visit("window", d.window);
  visit("error_after", d.error_after);
  visit("stale_after", d.stale_after);
}

}  // namespace

std::string RosWrapperParams::validate() const
{
  // Upper bounds: queue_size bounds the memory held by the subscriber queues (a burst must not
  // grow it without limit); the others only keep the values sane.
  ParameterCheck check;
  check.rule(!odom_frame_id.empty(), "odom_frame_id", "''", "must not be empty")
      .rule(!base_frame_id.empty(), "base_frame_id", "''", "must not be empty")
      .rule(odom_frame_id != base_frame_id, "base_frame_id", "'" + base_frame_id + "'",
            "must differ from odom_frame_id")
      .inRange("queue_size", queue_size, 1, 100)
      .inRange("path_max_length", path_max_length, 0, 1000000)
      .inRange("tf_timeout", tf_timeout, 0.0, 60.0)
      .inRange("mono16_max", mono16_max, 1.0, 65535.0)
      .inRangeAbove("sync_check_period", sync_check_period, 0.0, 3600.0);
  return check.ok() ? diagnostics.validate() : check.message();
}

ParameterReport loadParameters(const ros::NodeHandle& private_nh, StereoOdometryParams& core, RosWrapperParams& wrapper)
{
  ParameterReport report;
  TypedReader reader(private_nh, report);

  PipelineReader pipeline(reader);
  visitParameters(core, pipeline);

  std::map<std::string, std::set<std::string>> known;  // section -> fields
  for (const std::string& name : parameterNames())
  {
    const std::size_t slash = name.find('/');
    if (slash != std::string::npos)
      known[name.substr(0, slash)].insert(name.substr(slash + 1));
  }
  for (const auto& section : known)
  {
    for (const std::string& member : reader.members(section.first))
    {
      if (section.second.count(member) == 0)
      {
        report.warnings.push_back("unknown parameter " + private_nh.resolveName(section.first + "/" + member) +
                                  " is ignored (misspelt? the names are those of config/msd_vo.yaml)");
      }
    }
  }

  reader.read("odom_frame_id", wrapper.odom_frame_id);
  reader.read("base_frame_id", wrapper.base_frame_id);
  reader.read("publish_tf", wrapper.publish_tf);
  reader.read("invert_tf", wrapper.invert_tf);
  reader.read("approximate_sync", wrapper.approximate_sync);
  reader.read("queue_size", wrapper.queue_size);
  reader.read("path_max_length", wrapper.path_max_length);
  reader.read("tf_timeout", wrapper.tf_timeout);
  reader.read("mono16_max", wrapper.mono16_max);
  reader.read("images_rectified_upstream", wrapper.images_rectified_upstream);
  reader.read("sync_check_period", wrapper.sync_check_period);
  std::set<std::string> diagnostics_names;
  forEachDiagnosticsParameter(wrapper.diagnostics, [&](const std::string& name, auto& value) {
    reader.read("diagnostics/" + name, value);
    diagnostics_names.insert(name);
  });
  for (const std::string& member : reader.members("diagnostics"))
  {
    if (diagnostics_names.count(member) == 0)
    {
      report.warnings.push_back("unknown parameter " + private_nh.resolveName("diagnostics/" + member) +
                                " is ignored (misspelt? see the README's diagnostics parameters)");
    }
  }

  // Also after type errors (those values kept their defaults): the user gets every problem at once.
  // validate() messages name the parameter relative to the private namespace.
  const std::string prefix = private_nh.getNamespace() + ": ";
  const std::string bad_core = core.validate();
  if (!bad_core.empty())
    report.errors.push_back(prefix + bad_core);
  const std::string bad_wrapper = wrapper.validate();
  if (!bad_wrapper.empty())
    report.errors.push_back(prefix + bad_wrapper);
  return report;
}

std::string formatParameters(const RosWrapperParams& p)
{
  std::ostringstream out;
  out << "odom_frame_id: " << p.odom_frame_id << "\n"
      << "base_frame_id: " << p.base_frame_id << "\n"
      << "publish_tf: " << (p.publish_tf ? "true" : "false") << "\n"
      << "invert_tf: " << (p.invert_tf ? "true" : "false") << "\n"
      << "approximate_sync: " << (p.approximate_sync ? "true" : "false") << "\n"
      << "queue_size: " << p.queue_size << "\n"
      << "path_max_length: " << p.path_max_length << "\n"
      << "tf_timeout: " << p.tf_timeout << "\n"
      << "mono16_max: " << p.mono16_max << "\n"
      << "images_rectified_upstream: " << (p.images_rectified_upstream ? "true" : "false") << "\n"
      << "sync_check_period: " << p.sync_check_period << "\n";
  forEachDiagnosticsParameter(p.diagnostics, [&](const std::string& name, const auto& value) {
    out << "diagnostics/" << name << ": " << value << "\n";
  });
  return out.str();
}

}  // namespace msd_vo
