#include <sbd_cloth/ros/parameters.h>

#include <limits>
#include <sstream>

namespace sbd_cloth {
namespace {

using XmlRpc::XmlRpcValue;

/// Elements of a list that describeValue prints before shortening with ", ...".
constexpr int kMaxDescribedElements = 8;

constexpr std::size_t kAnyLength = std::numeric_limits<std::size_t>::max();

bool isNumber(const XmlRpcValue& value) {
  return value.getType() == XmlRpcValue::TypeInt || value.getType() == XmlRpcValue::TypeDouble;
}

bool isInteger(const XmlRpcValue& value) { return value.getType() == XmlRpcValue::TypeInt; }

double toDouble(const XmlRpcValue& value) {
  return value.getType() == XmlRpcValue::TypeInt ? static_cast<double>(static_cast<const int&>(value))
                                                 : static_cast<const double&>(value);
}

/// The value as written in YAML, without a type word: 3, 2.5, 'abc', [1, 2], {a: 1}.
void writeValue(std::ostream& out, const XmlRpcValue& value) {
  switch (value.getType()) {
    case XmlRpcValue::TypeBoolean:
      out << (static_cast<const bool&>(value) ? "true" : "false");
      break;
    case XmlRpcValue::TypeInt:
      out << static_cast<const int&>(value);
      break;
    case XmlRpcValue::TypeDouble:
      out << static_cast<const double&>(value);
      break;
    case XmlRpcValue::TypeString:
      out << "'" << static_cast<const std::string&>(value) << "'";
      break;
    case XmlRpcValue::TypeArray: {
      out << "[";
      for (int i = 0; i < value.size(); ++i) {
        if (i > 0) out << ", ";
        if (i == kMaxDescribedElements) {
          out << "...";
          break;
        }
        writeValue(out, value[i]);
      }
      out << "]";
      break;
    }
    case XmlRpcValue::TypeStruct: {
      out << "{";
      bool first = true;
      for (auto it = value.begin(); it != value.end(); ++it) {
        out << (first ? "" : ", ") << it->first << ": ";
        writeValue(out, it->second);
        first = false;
      }
      out << "}";
      break;
    }
    default:
      out << "<unsupported XmlRpc value>";
  }
}

/// "<key>: expected a list of numbers ..., but element 2 is the string 'a'".
[[noreturn]] void throwElementError(const std::string& key, const std::string& expected, int index,
                                    const XmlRpcValue& element) {
  throw ParameterError(key + ": expected " + expected + ", but element " + std::to_string(index) + " is " +
                       describeValue(element));
}

std::string listExpectation(std::size_t length, const char* element_word, const std::string& meaning) {
  if (length == kAnyLength) return std::string("a list of ") + element_word + "s " + meaning;
  return "a list of " + std::to_string(length) + " " + element_word + (length == 1 ? " " : "s ") + meaning;
}

/// Fetches key as a list, checking the type of the value, its length (unless kAnyLength) and every element.
/// Returns false when the key is not set.
template <typename ElementCheck>
bool fetchList(const ros::NodeHandle& nh, const std::string& key, std::size_t length,
               const char* element_word, const std::string& meaning, ElementCheck is_element,
               XmlRpcValue* list) {
  if (!nh.getParam(key, *list)) return false;
  const std::string full = fullKey(nh, key);
  const std::string expected = listExpectation(length, element_word, meaning);
  if (list->getType() != XmlRpcValue::TypeArray ||
      (length != kAnyLength && static_cast<std::size_t>(list->size()) != length)) {
    throw ParameterError(full + ": expected " + expected + ", got " + describeValue(*list));
  }
  for (int i = 0; i < list->size(); ++i) {
    if (!is_element((*list)[i])) throwElementError(full, expected, i, (*list)[i]);
  }
  return true;
}

}  // namespace

std::string describeValue(const XmlRpcValue& value) {
  std::ostringstream out;
  switch (value.getType()) {
    case XmlRpcValue::TypeBoolean:
      out << "the boolean ";
      break;
    case XmlRpcValue::TypeInt:
      out << "the integer ";
      break;
    case XmlRpcValue::TypeDouble:
      out << "the number ";
      break;
    case XmlRpcValue::TypeString:
      out << "the string ";
      break;
    case XmlRpcValue::TypeArray:
      out << "a list of " << value.size() << (value.size() == 1 ? " element " : " elements ");
      break;
    case XmlRpcValue::TypeStruct:
      out << "a map ";
      break;
    case XmlRpcValue::TypeInvalid:
      return "an empty value";
    default:
      break;
  }
  writeValue(out, value);
  return out.str();
}

std::string fullKey(const ros::NodeHandle& nh, const std::string& key) { return nh.resolveName(key); }

double readDouble(const ros::NodeHandle& nh, const std::string& key, double fallback,
                  const std::string& meaning) {
  XmlRpcValue value;
  if (!nh.getParam(key, value)) return fallback;
  if (!isNumber(value)) {
    throw ParameterError(fullKey(nh, key) + ": expected a number " + meaning + ", got " +
                         describeValue(value));
  }
  return toDouble(value);
}

int readInt(const ros::NodeHandle& nh, const std::string& key, int fallback, const std::string& meaning) {
  XmlRpcValue value;
  if (!nh.getParam(key, value)) return fallback;
  if (!isInteger(value)) {
    throw ParameterError(fullKey(nh, key) + ": expected an integer " + meaning + ", got " +
                         describeValue(value));
  }
  return static_cast<const int&>(value);
}

bool readBool(const ros::NodeHandle& nh, const std::string& key, bool fallback, const std::string& meaning) {
  XmlRpcValue value;
  if (!nh.getParam(key, value)) return fallback;
  if (value.getType() != XmlRpcValue::TypeBoolean) {
    throw ParameterError(fullKey(nh, key) + ": expected true or false " + meaning + ", got " +
                         describeValue(value));
  }
  return static_cast<const bool&>(value);
}

std::string readString(const ros::NodeHandle& nh, const std::string& key, const std::string& fallback,
                       const std::string& meaning) {
  XmlRpcValue value;
  if (!nh.getParam(key, value)) return fallback;
  if (value.getType() != XmlRpcValue::TypeString) {
    throw ParameterError(fullKey(nh, key) + ": expected a string " + meaning + ", got " +
                         describeValue(value));
  }
  return static_cast<const std::string&>(value);
}

std::vector<double> readDoubleList(const ros::NodeHandle& nh, const std::string& key, std::size_t length,
                                   const std::vector<double>& fallback, const std::string& meaning) {
  XmlRpcValue list;
  if (!fetchList(nh, key, length, "number", meaning, isNumber, &list)) return fallback;
  std::vector<double> result(list.size());
  for (int i = 0; i < list.size(); ++i) result[i] = toDouble(list[i]);
  return result;
}

std::vector<int> readIntList(const ros::NodeHandle& nh, const std::string& key, std::size_t length,
                             const std::vector<int>& fallback, const std::string& meaning) {
  XmlRpcValue list;
  if (!fetchList(nh, key, length, "integer", meaning, isInteger, &list)) return fallback;
  std::vector<int> result(list.size());
  for (int i = 0; i < list.size(); ++i) result[i] = static_cast<const int&>(list[i]);
  return result;
}

std::vector<double> readDoubleList(const ros::NodeHandle& nh, const std::string& key,
                                   const std::string& meaning) {
  return readDoubleList(nh, key, kAnyLength, {}, meaning);
}

std::vector<int> readIntList(const ros::NodeHandle& nh, const std::string& key, const std::string& meaning) {
  return readIntList(nh, key, kAnyLength, {}, meaning);
}

}  // namespace sbd_cloth
