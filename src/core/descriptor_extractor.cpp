#include "msd_vo/core/descriptor_extractor.h"

#include "msd_vo/core/gsurf_descriptor.h"
#include "msd_vo/core/msd_extractor.h"
#include "msd_vo/core/opencv_descriptors.h"
#include "msd_vo/core/surf_descriptor.h"

#include <opencv2/core.hpp>

#include <sstream>
#include <stdexcept>

namespace msd_vo
{

namespace
{

constexpr DescriptorType kAllTypes[] = { DescriptorType::Msd, DescriptorType::GSurf, DescriptorType::Surf,
                                         DescriptorType::Sift, DescriptorType::Orb };

std::string validNames()
{
  std::string names;
  for (const DescriptorType type : kAllTypes)
    names += (names.empty() ? "" : ", ") + toString(type);
  return names;
}

}  // namespace

std::vector<DescriptorType> availableDescriptorTypes()
{
  std::vector<DescriptorType> types;
  for (const DescriptorType type : kAllTypes)
  {
    if (type != DescriptorType::Sift || siftUnavailableReason().empty())
      types.push_back(type);
  }
  return types;
}

std::string toString(DescriptorType type)
{
  switch (type)
  {
    case DescriptorType::Msd:
      return "msd";
    case DescriptorType::GSurf:
      return "gsurf";
    case DescriptorType::Surf:
      return "surf";
    case DescriptorType::Sift:
      return "sift";
    case DescriptorType::Orb:
      return "orb";
  }
  return "unknown";
}

DescriptorType descriptorTypeFromString(const std::string& name)
{
  for (const DescriptorType type : kAllTypes)
  {
    if (toString(type) == name)
      return type;
  }
  throw std::invalid_argument("descriptor/type = " + name + ": must be one of " + validNames());
}

MsdParams DescriptorParams::msdParams() const
{
  MsdParams msd;
  msd.patch_sizes = patch_sizes;
  msd.sub_regions = sub_regions;
  return msd;
}

std::string DescriptorParams::validate() const
{
  try
  {
    descriptorTypeFromString(type);
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  if (type == toString(DescriptorType::Sift))
  {
    const std::string no_sift = siftUnavailableReason();
    if (!no_sift.empty())
      return "descriptor/type = sift: " + no_sift;
  }
  // MSD's fields are checked whatever the type, so a bad value in the file is reported even while
  // another descriptor is selected; patch_size likewise.
  const std::string msd = msdParams().validate();
  if (!msd.empty())
    return msd;
  std::ostringstream why;
  if (patch_size < 5 || patch_size % 2 == 0)
    why << "descriptor/patch_size = " << patch_size
        << ": must be odd and >= 5 px (one square patch centred on a pixel; the paper uses 25)";
  return why.str();
}

std::unique_ptr<DescriptorExtractor> makeDescriptorExtractor(const DescriptorParams& params)
{
  const std::string bad = params.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  switch (params.parsedType())
  {
    case DescriptorType::Msd:
      return std::make_unique<MsdExtractor>(params.msdParams());
    case DescriptorType::GSurf:
      return std::make_unique<GSurfDescriptor>(params.patch_size);
    case DescriptorType::Surf:
      return std::make_unique<SurfDescriptor>(params.patch_size);
    case DescriptorType::Sift:
      return std::make_unique<SiftDescriptor>(params.patch_size);
    case DescriptorType::Orb:
      return std::make_unique<OrbDescriptor>(params.patch_size);
  }
  throw std::invalid_argument("descriptor/type = " + params.type + ": must be one of " + validNames());
}

}  // namespace msd_vo
