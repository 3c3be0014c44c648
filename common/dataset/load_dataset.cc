#include "common/dataset/load_dataset.h"

#include "common/dataset/dataset_reader.h"

namespace spirl::dataset {

StatusOr<LoadedDataset> LoadDataset(const std::string& path) {
  SPIRL_ASSIGN_OR_RETURN(std::unique_ptr<DatasetReader> reader, DatasetReader::Open(path));
  LoadedDataset loaded;
  loaded.header = reader->header();
  while (true) {
    Episode episode;
    SPIRL_ASSIGN_OR_RETURN(bool more, reader->Next(&episode));
    if (!more) break;
    loaded.steps += episode.length();
    loaded.episodes.push_back(std::move(episode));
  }
  return loaded;
}

}  // namespace spirl::dataset
